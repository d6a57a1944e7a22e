//! Byte-identity against stored hashes: every shipped probe, every quality and cube
//! format (and every LUT variant and container of `iblbake lut`), baked by the binary
//! and compared file by file with `tests/golden/*.txt`, which were made by the build
//! before a change that must not change any output (the structure change, issue 9).
//!
//! When an output changes on purpose, regenerate the tables with the commands in
//! their first line's commit and say so in the commit message.

use crate::util::{iblbake, test_dir, testdata};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

fn sha256(path: &std::path::Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn table(name: &str) -> Vec<Vec<String>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(String::from).collect())
        .collect()
}

/// Bakes every case of `probe` in the table and compares every file's hash.
fn bakes_match(probe: &str) {
    // (quality, format, size, min-face, irradiance-size) -> file -> hash
    let mut cases: BTreeMap<[String; 5], BTreeMap<String, String>> = BTreeMap::new();
    for row in table("hashes.txt").into_iter().filter(|r| r[0] == probe) {
        let key = [
            row[1].clone(),
            row[2].clone(),
            row[3].clone(),
            row[4].clone(),
            row[5].clone(),
        ];
        cases
            .entry(key)
            .or_default()
            .insert(row[6].clone(), row[7].clone());
    }
    assert!(cases.len() >= 16, "{probe}: only {} cases", cases.len());
    let dir = test_dir(&format!("golden-{probe}"));
    let mut mismatches = Vec::new();
    for (k, (key, want)) in cases.iter().enumerate() {
        let out = dir.join(format!("case{k}"));
        let p = testdata(probe);
        let r = iblbake(
            &[
                "bake",
                p.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--quality",
                &key[0],
                "--format",
                &key[1],
                "--size",
                &key[2],
                "--min-face",
                &key[3],
                "--irradiance-size",
                &key[4],
                "--backend",
                "cpu",
            ],
            &dir,
        );
        assert!(
            r.status.success(),
            "{probe} {key:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let mut got: BTreeMap<String, String> = BTreeMap::new();
        for e in std::fs::read_dir(&out).unwrap() {
            let e = e.unwrap();
            let name: String = e.file_name().to_string_lossy().into();
            // The set's record (iblbake::io::output_set) came after the tables.
            if name != iblbake::io::output_set::RECORD {
                got.insert(name, sha256(&e.path()));
            }
        }
        if &got != want {
            let differ: Vec<_> = want
                .keys()
                .chain(got.keys())
                .filter(|f| want.get(*f) != got.get(*f))
                .collect();
            mismatches.push(format!("{key:?}: {differ:?}"));
        }
    }
    assert!(
        mismatches.is_empty(),
        "{probe}: outputs differ from the stored hashes:\n{}",
        mismatches.join("\n")
    );
}

#[test]
fn golden_blender_studio() {
    bakes_match("blender_studio.exr");
}

#[test]
fn golden_blender_sunset() {
    bakes_match("blender_sunset.hdr");
}

#[test]
fn golden_pmndrs_apartment() {
    bakes_match("pmndrs_apartment.exr");
}

#[test]
fn golden_luts() {
    let dir = test_dir("golden-luts");
    let mut mismatches = Vec::new();
    for row in table("lut_hashes.txt") {
        let (variant, size, format, zstd, file, want) =
            (&row[0], &row[1], &row[2], &row[3], &row[4], &row[5]);
        let out = dir.join(format!("{variant}-{file}"));
        let mut args = vec![
            "lut",
            "--variant",
            variant,
            "--size",
            size,
            "--backend",
            "cpu",
            "-o",
            out.to_str().unwrap(),
        ];
        // --format belongs to .ktx2 (the .png and .exr rows were made with the default).
        if file.ends_with(".ktx2") {
            args.extend(["--format", format]);
        }
        if zstd != "-" {
            args.extend(["--zstd", zstd]);
        }
        let r = iblbake(&args, &dir);
        let got = if r.status.success() {
            sha256(&out)
        } else {
            "error".into()
        };
        if &got != want {
            mismatches.push(format!("{variant} {file}: {got} (want {want})"));
        }
    }
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
}

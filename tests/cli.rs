//! The binary as a user runs it: outputs, exit codes and one-line errors naming the
//! file and the problem.

use crate::util::{self, tools};
use std::path::Path;
use std::process::{Command, Output};

fn iblbake(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_iblbake"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn lut_writes_every_container_with_metadata() {
    let dir = util::test_dir("cli_lut");
    for name in ["brdf_smith.ktx2", "brdf_smith.png", "brdf_smith.exr"] {
        let o = iblbake(
            &["lut", "--variant", "smith", "--size", "32", "-o", name],
            &dir,
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(
            o.stdout.is_empty() && o.stderr.is_empty(),
            "quiet on success"
        );
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            text.contains("iblbake.lut.variant") && text.contains("smith"),
            "{name} lacks its variant"
        );
        assert!(text.contains("NdotV"), "{name} lacks its axes");
    }
    if let Some(v) = tools::ktx2check() {
        tools::validate_ktx2(&v, &dir.join("brdf_smith.ktx2")).unwrap();
    }
    let o = iblbake(
        &[
            "lut",
            "--variant",
            "charlie",
            "--size",
            "16x8",
            "--format",
            "rg32f",
            "--zstd",
            "9",
            "-o",
            "sheen.ktx2",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Same inputs, same bytes.
    iblbake(&["lut", "--size", "16", "-o", "a.ktx2"], &dir);
    iblbake(&["lut", "--size", "16", "-o", "b.ktx2"], &dir);
    assert_eq!(
        std::fs::read(dir.join("a.ktx2")).unwrap(),
        std::fs::read(dir.join("b.ktx2")).unwrap()
    );
}

#[test]
fn bad_input_is_one_line_exit_2_and_nothing_written() {
    let dir = util::test_dir("cli_errors");
    std::fs::write(dir.join("notes.txt"), "hello").unwrap();
    std::fs::write(
        dir.join("broken.hdr"),
        "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n\x02\x02",
    )
    .unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["lut", "--size", "0", "-o", "x.ktx2"], "1..=16384"),
        (&["lut", "--size", "16385", "-o", "x.ktx2"], "1..=16384"),
        (&["lut", "--size", "4x", "-o", "x.ktx2"], "size"),
        (&["lut", "--variant", "ggx", "-o", "x.ktx2"], "--variant"),
        (&["lut", "-o", "x.jpg"], "x.jpg"),
        (
            &["lut", "--variant", "charlie", "-o", "x.png"],
            "outside [0, 1]",
        ),
        (&["lut", "-o", "missing/x.ktx2"], "missing/x.ktx2"),
        (&["info", "nothing.hdr"], "nothing.hdr"),
        (&["info", "notes.txt"], "notes.txt"),
        (&["info", "broken.hdr"], "broken.hdr"),
    ];
    for (args, needle) in cases {
        let o = iblbake(args, &dir);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {err:?}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "something was written: {left:?}");
    // Unknown enum values are rejected by clap with exit 2 as well.
    let o = iblbake(&["lut", "--format", "rgba8", "-o", "x.ktx2"], &dir);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn info_reports_the_probe() {
    let dir = util::test_dir("cli_info");
    let o = iblbake(
        &[
            "info",
            util::testdata("pmndrs_apartment.exr").to_str().unwrap(),
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "512 x 256",
        "negative texels:   11",
        "NaN texels:        0",
        "brightest texel:",
        "solid-angle-weighted",
    ] {
        assert!(out.contains(needle), "info lacks {needle:?}:\n{out}");
    }
    let o = iblbake(
        &[
            "info",
            "--json",
            util::testdata("blender_sunset.hdr").to_str().unwrap(),
        ],
        &dir,
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["width"], 1024);
    assert_eq!(v["brightest"]["value"][0], 6496.0);
}

#[test]
fn help_shows_defaults() {
    let dir = util::test_dir("cli_help");
    let o = iblbake(&["lut", "--help"], &dir);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("[default: smith]")
            && out.contains("[default: 128]")
            && out.contains("[default: rg16f]"),
        "{out}"
    );
}

//! Numerical stress: extreme and degenerate probes through the whole bake. No NaN, Inf
//! or negative value may ever reach an output file.

use crate::util;
use std::path::Path;

fn bake(dir: &Path, args: &[&str]) -> std::process::Output {
    util::iblbake(args, dir)
}

fn assert_clean_outputs(dir: &Path, what: &str) {
    for name in ["specular.ktx2", "irradiance.ktx2"] {
        let v = util::ktx_values(&dir.join(name));
        let bad = v.iter().filter(|x| !x.is_finite() || **x < 0.0).count();
        assert_eq!(bad, 0, "{what}: {name} holds {bad} NaN/Inf/negative values");
    }
    let sh: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("sh9.json")).unwrap()).unwrap();
    for c in sh["coefficients"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|c| c.as_array().unwrap())
    {
        assert!(
            c.as_f64().is_some_and(f64::is_finite),
            "{what}: sh9 holds {c}"
        );
    }
}

/// A synthetic probe: texel (x, y) -> RGB.
type ProbeFn = Box<dyn Fn(usize, usize) -> [f32; 3] + Sync>;

#[test]
fn extreme_probes_bake_clean_on_every_quality() {
    let dir = util::test_dir("stress");
    let probes: Vec<(&str, ProbeFn)> = vec![
        (
            "sun1e6",
            Box::new(|x, y| {
                if (x, y) == (40, 9) {
                    [1e6; 3]
                } else {
                    [0.2, 0.3, 0.4]
                }
            }),
        ),
        (
            "one_texel",
            Box::new(|x, y| {
                if (x, y) == (7, 20) {
                    [5.0, 1.0, 0.0]
                } else {
                    [0.0; 3]
                }
            }),
        ),
        ("tiny_1e-30", Box::new(|_, _| [1e-30; 3])),
        ("bright_6e4", Box::new(|_, _| [6e4; 3])),
        ("black", Box::new(|_, _| [0.0; 3])),
    ];
    for (name, f) in &probes {
        util::write_probe(&dir.join(format!("{name}.exr")), 64, 32, f);
        for quality in ["draft", "default", "high", "reference"] {
            let out = format!("{name}_{quality}");
            let o = bake(
                &dir,
                &[
                    "bake",
                    &format!("{name}.exr"),
                    "-o",
                    &out,
                    "--size",
                    "16",
                    "--min-face",
                    "4",
                    "--irradiance-size",
                    "4",
                    "--outputs",
                    "specular,irradiance,sh",
                    "--quality",
                    quality,
                ],
            );
            assert!(
                o.status.success(),
                "{name} {quality}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert_clean_outputs(&dir.join(&out), &format!("{name} {quality}"));
        }
    }
    // The constant probes stay constant through f16: 6e4 is representable, 1e-30 is 0.
    let v = util::ktx_values(&dir.join("bright_6e4_default/specular.ktx2"));
    assert!(
        v.chunks_exact(4).all(|t| t[..3] == [60_000.0_f32; 3]),
        "{:?}",
        &v[..4]
    );
}

#[test]
fn f16_overflow_is_reported_and_rgba32f_keeps_it() {
    let dir = util::test_dir("stress_f16");
    util::write_probe(&dir.join("hot.exr"), 64, 32, |_, y| {
        if y < 16 {
            [1e5; 3]
        } else {
            [1.0; 3]
        }
    });
    let o = bake(
        &dir,
        &[
            "bake",
            "hot.exr",
            "-o",
            "h16",
            "--size",
            "8",
            "--min-face",
            "4",
            "--outputs",
            "specular,irradiance",
        ],
    );
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("exceed 65504") && err.contains("rgba32f"),
        "{err}"
    );
    assert_clean_outputs_partial(&dir.join("h16"));
    let o = bake(
        &dir,
        &[
            "bake",
            "hot.exr",
            "-o",
            "h32",
            "--size",
            "8",
            "--min-face",
            "4",
            "--outputs",
            "specular,irradiance",
            "--format",
            "rgba32f",
        ],
    );
    assert!(o.status.success());
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("exceed"),
        "no clamp in rgba32f"
    );
    let v = util::ktx_values(&dir.join("h32/specular.ktx2"));
    assert!(v.iter().any(|x| *x > 65504.0));
}

fn assert_clean_outputs_partial(dir: &Path) {
    for name in ["specular.ktx2", "irradiance.ktx2"] {
        assert!(
            util::ktx_values(&dir.join(name))
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0),
            "{name}"
        );
    }
}

#[test]
fn degenerate_and_non_finite_probes_are_errors_or_sanitised() {
    let dir = util::test_dir("stress_bad");
    util::write_probe(&dir.join("two_by_one.exr"), 2, 1, |_, _| [1.0; 3]);
    let o = bake(&dir, &["bake", "two_by_one.exr", "-o", "a"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("4x2"));
    util::write_probe(&dir.join("mixed.exr"), 16, 8, |x, _| match x {
        1 => [f32::NAN, 1.0, 1.0],
        2 => [f32::INFINITY, 1.0, 1.0],
        3 => [1.0, f32::NEG_INFINITY, 1.0],
        _ => [1.0; 3],
    });
    let o = bake(&dir, &["bake", "mixed.exr", "-o", "b"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("24 texels hold NaN or Inf"), "{err}");
    let o = bake(
        &dir,
        &[
            "bake",
            "mixed.exr",
            "-o",
            "c",
            "--sanitize",
            "--size",
            "8",
            "--min-face",
            "4",
            "--outputs",
            "specular,irradiance,sh",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean_outputs(&dir.join("c"), "sanitised");
}

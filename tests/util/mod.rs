//! Shared test helpers: the one approximate-comparison helper and fixtures.
#![allow(dead_code, reason = "each test module uses a subset")]

/// Worst absolute difference between two equally long float slices, with its index.
#[must_use]
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> (f64, usize) {
    assert_eq!(a.len(), b.len(), "compared slices differ in length");
    let mut worst = (0.0f64, 0usize);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).abs();
        if d > worst.0 || d.is_nan() {
            worst = (if d.is_nan() { f64::INFINITY } else { d }, i);
        }
    }
    worst
}

/// The seed and member count of a family test: `IBLBAKE_FAMILY=seed,count` names them,
/// else the clock's seed and `count` members.
pub fn family_seed(count: usize) -> (u64, usize) {
    match std::env::var("IBLBAKE_FAMILY") {
        Ok(spec) => {
            let v: Vec<u64> = spec.split(',').map(|s| s.trim().parse().unwrap()).collect();
            (v[0], v.get(1).map_or(count, |&c| c as usize))
        }
        Err(_) => (
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_secs(),
            count,
        ),
    }
}

pub mod ship;
pub mod tools;

/// Runs a test body once per backend, as `name::cpu` and `name::gpu` (ripgrep's
/// `rgtest!`); the GPU half is in the slow tier (`--include-ignored`), where a missing
/// adapter fails it with IBLBAKE_REQUIRE_GPU=1 (CI, on lavapipe) and is a loud skip
/// otherwise.
macro_rules! backend_test {
    ($name:ident, $body:expr) => {
        mod $name {
            use super::*;
            #[test]
            fn cpu() {
                ($body)(&crate::gpu::CPU);
            }
            #[test]
            #[ignore = "gpu: the GPU backend (an adapter; lavapipe in CI)"]
            fn gpu() {
                if let Some(backend) = crate::gpu::gpu_or_skip(module_path!()) {
                    ($body)(backend);
                }
            }
        }
    };
}

/// A fresh, empty folder under target/ for one test's files.
pub fn test_dir(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Path of a file in testdata/.
pub fn testdata(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("testdata")
        .join(name)
}

/// The three shared real probes.
pub const PROBES: [&str; 3] = [
    "blender_studio.exr",
    "blender_sunset.hdr",
    "pmndrs_apartment.exr",
];

/// Runs the binary in `cwd` with a LUT cache under target/ (never the user's).
pub fn iblbake(args: &[&str], cwd: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_iblbake"))
        .args(args)
        .current_dir(cwd)
        .env(
            "IBLBAKE_CACHE_DIR",
            std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("lut-cache"),
        )
        .output()
        .expect("binary runs")
}

/// Writes an RGB f32 EXR probe of `w` x `h` from `f(x, y)`.
pub fn write_probe(
    path: &std::path::Path,
    w: usize,
    h: usize,
    f: impl Fn(usize, usize) -> [f32; 3] + Sync,
) {
    exr::prelude::write_rgb_file(path, w, h, |x, y| {
        let v = f(x, y);
        (v[0], v[1], v[2])
    })
    .unwrap();
}

/// Every value of every level of a KTX2 cube written as RGBA16F or RGBA32F.
pub fn ktx_values(path: &std::path::Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    let r = ::ktx2::Reader::new(&bytes[..]).unwrap();
    let f32s = r.header().type_size == 4;
    r.levels()
        .flat_map(|l| {
            if f32s {
                l.data
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect::<Vec<_>>()
            } else {
                l.data
                    .chunks_exact(2)
                    .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32())
                    .collect()
            }
        })
        .collect()
}

/// Whether `IBLBAKE_BLESS=1`: generated and golden files are rewritten instead of
/// compared.
pub fn blessing() -> bool {
    std::env::var_os("IBLBAKE_BLESS").is_some_and(|v| v == "1")
}

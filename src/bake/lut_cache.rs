//! A disk cache for the bake's LUTs, so that batch-baking probes computes each LUT once.
//!
//! LUTs depend on nothing but their plan, so a cached table is keyed by the producer
//! version, variant, size and sample count, and holds the exact f32 values with a sha256
//! of them: a damaged or foreign file is ignored and rebuilt, never trusted. Outputs are
//! byte-identical with and without the cache.

use crate::io::atomic::write_atomic;
use crate::plan::lut::LutPlan;
use crate::texture::BrdfLut;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The cache folder: `IBLBAKE_CACHE_DIR`, else `$XDG_CACHE_HOME/iblbake`, else
/// `$HOME/.cache/iblbake`; `None` if none of them is set.
#[must_use]
pub fn default_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("IBLBAKE_CACHE_DIR") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("iblbake"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("iblbake"))
}

fn file_name(plan: &LutPlan) -> String {
    format!(
        "{}-lut-{}-{}x{}-n{}.bin",
        crate::PRODUCER.replace(' ', "-"),
        plan.variant.name(),
        plan.width,
        plan.height,
        plan.lattice.len()
    )
}

/// The LUT of `plan`, from `dir` if a valid copy is there, else built by `build` and
/// stored (best effort: a cache that cannot be written is skipped, not an error).
pub fn load_or_build(
    dir: Option<&Path>,
    plan: &LutPlan,
    build: impl FnOnce() -> BrdfLut,
) -> BrdfLut {
    let Some(dir) = dir else { return build() };
    let path = dir.join(file_name(plan));
    let n = (plan.width * plan.height) as usize;
    if let Ok(bytes) = std::fs::read(&path) {
        if bytes.len() == 32 + n * 8 && Sha256::digest(&bytes[32..])[..] == bytes[..32] {
            let texels = bytes[32..]
                .chunks_exact(8)
                .map(|b| {
                    [
                        f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                        f32::from_le_bytes([b[4], b[5], b[6], b[7]]),
                    ]
                })
                .collect();
            return BrdfLut {
                width: plan.width,
                height: plan.height,
                variant: plan.variant,
                texels,
            };
        }
    }
    let lut = build();
    let payload: Vec<u8> = lut
        .texels
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut bytes = Sha256::digest(&payload).to_vec();
    bytes.extend_from_slice(&payload);
    if std::fs::create_dir_all(dir).is_ok() {
        let _ = write_atomic(&path, &bytes);
    }
    lut
}

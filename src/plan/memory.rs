//! The bake's peak memory, estimated before any work from the settings and the decoded
//! probe (`--max-memory`).

use crate::plan::settings::{BakeSettings, Output};
use crate::texture::{Equirect, PixelFormat};
use crate::{Error, Result};

/// What a probe holds while it bakes, from the decoded probe and its file (never from
/// what a header claims): the memory estimate's probe terms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProbeFootprint {
    /// Texels of the probe.
    pub texels: u64,
    /// Bytes of its texel storage as decoded ([`Equirect::storage_bytes`]).
    pub storage_bytes: u64,
    /// Bytes of the file it was read from (held while it decodes).
    pub file_bytes: u64,
}

impl ProbeFootprint {
    /// The footprint of `probe`, decoded from a file of `file_bytes` bytes.
    #[must_use]
    pub fn of(probe: &Equirect, file_bytes: u64) -> Self {
        ProbeFootprint {
            texels: probe.len() as u64,
            storage_bytes: probe.storage_bytes(),
            file_bytes,
        }
    }
}

impl BakeSettings {
    /// Peak memory of a bake of `probe` (as decoded, with the size of its file), in
    /// bytes. Measured (release, this machine kind): the specular chain peaks at ~43
    /// bytes per level-0 texel (the resample's pair of cubes, the cubes and the encoded
    /// file; cubes are encoded from their texels, with no RGBA copy: face 2048, 1217 MB
    /// peak with a 512 source pyramid, `scripts/bench-memory.sh`), counted as 46 (58 for
    /// 32-bit floats; the pyramid's 64 per texel of its top face on top, its levels and
    /// their light and area moments); the Charlie chain ~43 more; the probe is its
    /// storage as decoded (4, 6 or 12 bytes per texel, `texture::equirect::ProbeTexels`)
    /// plus its 1-byte-per-texel mask and the file's bytes while it decodes.
    #[must_use]
    pub fn memory_estimate(&self, probe: ProbeFootprint) -> u64 {
        let cube = |n: u32| 6 * u64::from(n) * u64::from(n);
        let per_texel: u64 = match self.format {
            PixelFormat::Rgba32f | PixelFormat::Rg32f => 58,
            _ => 46,
        };
        let specular = if self.outputs.has(Output::Specular) {
            cube(self.face_size) * per_texel
        } else {
            0
        };
        let irradiance = if self.outputs.has(Output::Irradiance) {
            cube(self.irradiance_size) * per_texel
        } else {
            0
        };
        // The Charlie chain, its RGBA copy and encoded bytes, and the ring cells: measured
        // +43 bytes per level-0 texel at face 512 (release, 125 -> 191 MB peak).
        let charlie = if self.outputs.has(Output::Charlie) {
            cube(self.face_size) * 48
        } else {
            0
        };
        let source = self.fast.as_ref().map_or(0, |f| cube(f.source_size) * 64);
        const BASE: u64 = 64 << 20;
        BASE + specular
            + irradiance
            + charlie
            + source
            + probe.storage_bytes
            + probe.texels
            + probe.file_bytes
    }

    /// Fails if [`BakeSettings::memory_estimate`] exceeds `limit` bytes, saying what the
    /// bake would need.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `--max-memory`.
    pub fn check_memory(&self, probe: ProbeFootprint, limit: u64) -> Result<()> {
        let need = self.memory_estimate(probe);
        let probe_texels = probe.texels;
        if need > limit {
            let gib = |b: u64| b as f64 / f64::from(1u32 << 30);
            return Err(Error::invalid(
                "--max-memory",
                format!("{:.1}G", gib(limit)),
                format!(
                    "this bake would need ~{:.1} GiB (--size {}{}); lower --size or raise --max-memory",
                    gib(need),
                    self.face_size,
                    if probe_texels > 0 {
                        format!(", a {probe_texels}-texel probe")
                    } else {
                        String::new()
                    }
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::settings::BakeOptions;

    #[test]
    fn the_charlie_chain_counts_in_the_memory_estimate() {
        // Measured peak RSS (release, blender_sunset.hdr 2048 x 1024, face 512, CPU):
        // specular 125 MB, specular + charlie 191 MB. The estimate covers both and
        // grows by at least the measured difference.
        let at = |outputs: Vec<Output>| {
            BakeSettings::build(&BakeOptions {
                size: 512,
                outputs,
                ..BakeOptions::default()
            })
            .unwrap()
            .memory_estimate(ProbeFootprint {
                texels: 2048 * 1024,
                // The file is Radiance: kept as RGBE.
                storage_bytes: 4 * 2048 * 1024,
                file_bytes: 1_246_347,
            })
        };
        let plain = at(vec![Output::Specular]);
        let sheen = at(vec![Output::Specular, Output::Charlie]);
        assert!(plain >= 125 << 20, "{plain}");
        assert!(sheen >= 191 << 20, "{sheen}");
        assert!(sheen - plain >= 66 << 20, "{}", sheen - plain);
    }

    #[test]
    fn the_estimate_covers_a_face_2048_bake_without_overshooting() {
        // Measured peak RSS (release, CPU, `scripts/bench-memory.sh`): the shipped sunset
        // nearest-upsampled to a flat 2048 x 1024 Radiance file (8388659 bytes), face
        // 2048, 1217 MB (the certificate's 512 source pyramid included). The estimate covers it, and stays within 1.3x of it (so
        // `--max-memory` does not refuse a bake that fits).
        let settings = BakeSettings::build(&BakeOptions {
            size: 2048,
            ..BakeOptions::default()
        })
        .unwrap();
        let texels = 2048 * 1024;
        let estimate = settings.memory_estimate(ProbeFootprint {
            texels,
            storage_bytes: 4 * texels,
            file_bytes: 8_388_659,
        });
        let measured: u64 = 1217 << 20;
        assert!(estimate >= measured, "{estimate}");
        assert!(estimate as f64 <= 1.3 * measured as f64, "{estimate}");
    }

    #[test]
    fn the_estimate_follows_the_probe_storage() {
        // Measured peak RSS (release, CPU, default settings): a flat 16384 x 8192
        // Radiance file (536870964 bytes) kept as RGBE, 1055568 KB.
        let settings = BakeSettings::build(&BakeOptions::default()).unwrap();
        let texels = 16384 * 8192;
        let at = |bytes_per_texel: u64| {
            settings.memory_estimate(ProbeFootprint {
                texels,
                storage_bytes: bytes_per_texel * texels,
                file_bytes: 536_870_964,
            })
        };
        let (rgbe, half, f32) = (at(4), at(6), at(12));
        assert!(rgbe >= 1_055_568 << 10, "{rgbe}");
        assert_eq!(half - rgbe, 2 * texels);
        assert_eq!(f32 - rgbe, 8 * texels);
        // From the decoded probe itself: its storage, never a header's claim.
        let probe = Equirect::from_rgbe(4, 2, vec![[1, 2, 3, 128]; 8]);
        let fp = ProbeFootprint::of(&probe, 100);
        assert_eq!((fp.texels, fp.storage_bytes, fp.file_bytes), (8, 32, 100));
    }
}

//! The equirect (lat-long) light probe and its statistics.

use crate::math::direction::equirect_texel_direction;
use crate::math::solid_angle::equirect_texel_solid_angle;
use glam::DVec3;

/// An equirect probe of linear radiance, RGB, texel (x, y) at `texels[y * width + x]`,
/// row 0 the top (+Y). Values are as decoded: they may hold negatives, NaN or Inf until
/// [`Equirect::sanitize`] or the bake's validation has dealt with them.
#[derive(Clone, Debug, PartialEq)]
pub struct Equirect {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Channels the file held (3 for RGB, 4 for RGBA; alpha is dropped on decode).
    pub source_channels: u8,
    /// Radiance per texel (cd/m^2, or whatever unit the probe uses), RGB.
    pub texels: Vec<[f32; 3]>,
}

/// Per-channel and whole-probe statistics, as printed by `iblbake info`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeStats {
    /// Minimum per channel over finite values.
    pub min: [f64; 3],
    /// Maximum per channel over finite values.
    pub max: [f64; 3],
    /// Plain mean per channel over finite values (every texel counts the same).
    pub mean: [f64; 3],
    /// Texels with at least one NaN channel.
    pub nan_texels: u64,
    /// Texels with at least one +Inf channel.
    pub pos_inf_texels: u64,
    /// Texels with at least one -Inf channel.
    pub neg_inf_texels: u64,
    /// Texels with at least one finite negative channel.
    pub negative_texels: u64,
    /// Solid-angle-weighted mean radiance per channel, (1 / 4 pi) Integral L dw, with
    /// negative values clamped to 0 as the contract does before any bake; non-finite
    /// texels are left out.
    pub weighted_mean: [f64; 3],
    /// The texel with the largest finite luminance (Rec. 709 weights): (x, y).
    pub brightest_texel: (u32, u32),
    /// Its direction (world space, unit).
    pub brightest_direction: [f64; 3],
    /// Its value.
    pub brightest_value: [f32; 3],
}

/// Rec. 709 luminance weights.
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

impl Equirect {
    /// Number of texels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.texels.len()
    }

    /// True for a probe with no texel (never produced by the decoders).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.texels.is_empty()
    }

    /// Statistics of the probe as decoded.
    #[must_use]
    pub fn stats(&self) -> ProbeStats {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        let mut sum = [0.0f64; 3];
        let mut finite_count = [0u64; 3];
        let (mut nan, mut pinf, mut ninf, mut neg) = (0, 0, 0, 0);
        let mut weighted = [0.0f64; 3];
        let mut best = (f64::NEG_INFINITY, 0usize);
        let w = self.width as usize;
        for (y, row) in self.texels.chunks_exact(w).enumerate() {
            let dw = equirect_texel_solid_angle(y as u32, self.width, self.height);
            let mut row_sum = [0.0f64; 3];
            for (x, t) in row.iter().enumerate() {
                if t.iter().any(|c| c.is_nan()) {
                    nan += 1;
                }
                if t.contains(&f32::INFINITY) {
                    pinf += 1;
                }
                if t.contains(&f32::NEG_INFINITY) {
                    ninf += 1;
                }
                if t.iter().any(|&c| c.is_finite() && c < 0.0) {
                    neg += 1;
                }
                let mut finite = true;
                for c in 0..3 {
                    let v = f64::from(t[c]);
                    if v.is_finite() {
                        min[c] = min[c].min(v);
                        max[c] = max[c].max(v);
                        sum[c] += v;
                        finite_count[c] += 1;
                    } else {
                        finite = false;
                    }
                }
                if finite {
                    for c in 0..3 {
                        row_sum[c] += f64::from(t[c]).max(0.0);
                    }
                    let lum: f64 = (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum();
                    if lum > best.0 {
                        best = (lum, y * w + x);
                    }
                }
            }
            for c in 0..3 {
                weighted[c] += row_sum[c] * dw;
            }
        }
        let four_pi = 4.0 * std::f64::consts::PI;
        let (bx, by) = ((best.1 % w) as u32, (best.1 / w) as u32);
        let d: DVec3 = equirect_texel_direction(bx, by, self.width, self.height);
        let fix = |v: f64| if v.is_finite() { v } else { f64::NAN };
        ProbeStats {
            min: min.map(fix),
            max: max.map(fix),
            mean: std::array::from_fn(|c| sum[c] / finite_count[c].max(1) as f64),
            nan_texels: nan,
            pos_inf_texels: pinf,
            neg_inf_texels: ninf,
            negative_texels: neg,
            weighted_mean: weighted.map(|v| v / four_pi),
            brightest_texel: (bx, by),
            brightest_direction: d.to_array(),
            brightest_value: self.texels.get(best.1).copied().unwrap_or([0.0; 3]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_probe_stats() {
        let p = Equirect {
            width: 64,
            height: 32,
            source_channels: 3,
            texels: vec![[2.0, 3.0, 0.5]; 64 * 32],
        };
        let s = p.stats();
        for c in 0..3 {
            assert!((s.weighted_mean[c] - f64::from(p.texels[0][c])).abs() < 1e-12);
        }
        assert_eq!(s.min, [2.0, 3.0, 0.5]);
        assert_eq!(
            s.nan_texels + s.pos_inf_texels + s.neg_inf_texels + s.negative_texels,
            0
        );
    }

    #[test]
    fn counts_bad_texels_and_finds_the_sun() {
        let mut p = Equirect {
            width: 8,
            height: 4,
            source_channels: 3,
            texels: vec![[1.0; 3]; 32],
        };
        p.texels[1] = [f32::NAN, 0.0, 0.0];
        p.texels[2] = [f32::INFINITY, f32::NEG_INFINITY, 0.0];
        p.texels[3] = [-0.5, 1.0, 1.0];
        p.texels[8 + 4] = [100.0, 90.0, 80.0]; // row 1, column 4: looks along +X above the horizon
        let s = p.stats();
        assert_eq!(
            (
                s.nan_texels,
                s.pos_inf_texels,
                s.neg_inf_texels,
                s.negative_texels
            ),
            (1, 1, 1, 1)
        );
        assert_eq!(s.brightest_texel, (4, 1));
        assert_eq!(s.brightest_value, [100.0, 90.0, 80.0]);
        assert!(s.brightest_direction[0] > 0.0 && s.brightest_direction[1] > 0.0);
        assert_eq!(s.min[0], -0.5);
        assert_eq!(s.max[0], 100.0);
    }
}

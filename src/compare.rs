//! Error metrics between a result and a reference cube: the one comparison helper of
//! tests, benchmarks and reports.

use crate::math::solid_angle::cube_texel_solid_angle;
use crate::texture::equirect::LUMINANCE;
use crate::texture::Cubemap;

/// Errors of one cube against its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubeError {
    /// sqrt(sum dw |f - r|^2 / sum dw |r|^2) over texels and RGB channels.
    pub rel_rmse: f64,
    /// 99th percentile over texels of |lum(f) - lum(r)| / lum(r).
    pub p99_rel: f64,
    /// Largest lum(f) / lum(r) over texels.
    pub max_ratio: f64,
}

/// Compares `got` with `want` (same size).
///
/// # Panics
/// If the sizes differ (a programming error, not user data).
#[must_use]
pub fn cube_error(got: &Cubemap, want: &Cubemap) -> CubeError {
    assert_eq!(got.size, want.size, "compared cubes differ in size");
    let n = got.size;
    let (mut num, mut den) = (0.0f64, 0.0f64);
    let mut rel = Vec::with_capacity(got.texels.len());
    let mut max_ratio = 0.0f64;
    for (k, (g, w)) in got.texels.iter().zip(&want.texels).enumerate() {
        let (i, j) = (k as u32 % n, (k as u32 / n) % n);
        let dw = cube_texel_solid_angle(i, j, n);
        let lum = |t: &[f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
        for c in 0..3 {
            num += dw * (f64::from(g[c]) - f64::from(w[c])).powi(2);
            den += dw * f64::from(w[c]).powi(2);
        }
        let (lg, lw) = (lum(g), lum(w));
        let r = if lw > 0.0 {
            (lg - lw).abs() / lw
        } else if lg == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        rel.push(r);
        if lw > 0.0 {
            max_ratio = max_ratio.max(lg / lw);
        }
    }
    rel.sort_by(f64::total_cmp);
    let p99 = rel[((rel.len() as f64 * 0.99) as usize).min(rel.len() - 1)];
    CubeError {
        rel_rmse: if den > 0.0 {
            (num / den).sqrt()
        } else {
            num.sqrt()
        },
        p99_rel: p99,
        max_ratio,
    }
}

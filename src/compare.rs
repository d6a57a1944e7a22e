//! Error metrics between a result and a reference cube: the one comparison helper of
//! tests, benchmarks and reports.

use crate::math::direction::CubeFace;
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
    texel_error(
        got.texels
            .iter()
            .zip(&want.texels)
            .enumerate()
            .map(|(k, (g, w))| {
                let (i, j) = (k as u32 % n, (k as u32 / n) % n);
                (
                    cube_texel_solid_angle(i, j, n),
                    g.map(f64::from),
                    w.map(f64::from),
                )
            }),
    )
}

/// Compares `got` at the texels `at` (face, i, j) with reference values `want` there;
/// the metrics estimate [`cube_error`]'s from a subset of texels.
#[must_use]
pub fn sampled_error(got: &Cubemap, at: &[(CubeFace, u32, u32)], want: &[[f64; 3]]) -> CubeError {
    let n = got.size;
    texel_error(at.iter().zip(want).map(|(&(face, i, j), w)| {
        (
            cube_texel_solid_angle(i, j, n),
            got.get(face, i, j).map(f64::from),
            *w,
        )
    }))
}

/// The metrics over (solid angle, result, reference) triples.
fn texel_error(texels: impl Iterator<Item = (f64, [f64; 3], [f64; 3])>) -> CubeError {
    let lum = |t: &[f64; 3]| (0..3).map(|c| LUMINANCE[c] * t[c]).sum::<f64>();
    let (mut num, mut den) = (0.0f64, 0.0f64);
    let mut rel = Vec::new();
    let mut max_ratio = 0.0f64;
    for (dw, g, w) in texels {
        for c in 0..3 {
            num += dw * (g[c] - w[c]).powi(2);
            den += dw * w[c].powi(2);
        }
        let (lg, lw) = (lum(&g), lum(&w));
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
    let p99 = if rel.is_empty() {
        0.0
    } else {
        rel[((rel.len() as f64 * 0.99) as usize).min(rel.len() - 1)]
    };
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

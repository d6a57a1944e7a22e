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
    /// Largest |lum(f) - lum(r)| / lum(r) over texels.
    pub max_rel: f64,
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
    let max_rel = rel.iter().copied().fold(0.0, f64::max);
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
        max_rel,
    }
}

/// Differences of two 8-bit images, per pixel the largest channel difference in 8-bit
/// levels, over the pixels a group is given for.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ImageDiff {
    /// Pixels compared.
    pub pixels: usize,
    /// Largest per-pixel difference.
    pub max: u8,
    /// Mean per-pixel difference.
    pub mean: f64,
    /// Median, 95th and 99th percentile.
    pub p50: u8,
    /// See `p50`.
    pub p95: u8,
    /// See `p50`.
    pub p99: u8,
    /// Per group: (pixels, mean, p95, max).
    #[serde(skip)]
    pub groups: Vec<(usize, f64, u8, u8)>,
}

impl ImageDiff {
    /// The fraction of compared pixels (`group` not `None`) whose difference exceeds
    /// `levels`.
    #[must_use]
    pub fn over(&self, per_pixel: &[u8], group: &[Option<usize>], levels: u8) -> f64 {
        let n = per_pixel
            .iter()
            .zip(group)
            .filter(|(&d, g)| g.is_some() && d > levels)
            .count();
        n as f64 / self.pixels.max(1) as f64
    }
}

/// Per-pixel difference (largest channel, 8-bit levels) of two RGB images of the same
/// size.
///
/// # Panics
/// If the sizes differ (a programming error; callers check the decoded sizes).
#[must_use]
pub fn pixel_differences(got: &[u8], want: &[u8]) -> Vec<u8> {
    assert_eq!(got.len(), want.len(), "compared images differ in size");
    got.chunks_exact(3)
        .zip(want.chunks_exact(3))
        .map(|(g, w)| (0..3).map(|c| g[c].abs_diff(w[c])).max().unwrap_or(0))
        .collect()
}

/// Statistics of `per_pixel` (from [`pixel_differences`]) over the pixels whose
/// `group` is `Some(k)` (`None`: not compared, e.g. near a silhouette), overall and per
/// group `0..groups`.
#[must_use]
pub fn image_diff(per_pixel: &[u8], group: &[Option<usize>], groups: usize) -> ImageDiff {
    let stats = |v: &mut Vec<u8>| -> (usize, f64, u8, u8, u8, u8) {
        if v.is_empty() {
            return (0, 0.0, 0, 0, 0, 0);
        }
        v.sort_unstable();
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        let mean = v.iter().map(|&d| f64::from(d)).sum::<f64>() / v.len() as f64;
        (v.len(), mean, q(0.5), q(0.95), q(0.99), v[v.len() - 1])
    };
    let mut all = Vec::new();
    let mut by = vec![Vec::new(); groups];
    for (&d, g) in per_pixel.iter().zip(group) {
        if let Some(k) = *g {
            all.push(d);
            if let Some(b) = by.get_mut(k) {
                b.push(d);
            }
        }
    }
    let (pixels, mean, p50, p95, p99, max) = stats(&mut all);
    ImageDiff {
        pixels,
        max,
        mean,
        p50,
        p95,
        p99,
        groups: by
            .iter_mut()
            .map(|v| {
                let (n, mean, _, p95, _, max) = stats(v);
                (n, mean, p95, max)
            })
            .collect(),
    }
}

/// A picture of `per_pixel`: the difference times 8 in grey, red where it exceeds
/// `levels`, dark blue where not compared.
#[must_use]
pub fn diff_picture(per_pixel: &[u8], group: &[Option<usize>], levels: u8) -> Vec<u8> {
    per_pixel
        .iter()
        .zip(group)
        .flat_map(|(&d, g)| match g {
            None => [0, 0, 48],
            Some(_) if d > levels => [255, 40, 40],
            Some(_) => [d.saturating_mul(8); 3],
        })
        .collect()
}

//! The fast specular prefilter and irradiance (plan in `bake::fast`).
//!
//! With n = v = R, h = normalize(l + R) and (R.h)^2 = (1 + R.l) / 2, so the contract's
//! kernel D(h) max(R.l, 0) is a function of mu = R.l alone:
//! K(mu) = D(sqrt((1 + mu) / 2)) max(mu, 0). Each output texel is a weighted mean of
//! source texels with weights K(R.l) dw; the denominator is the kernel's integral over
//! the remainder (which covers the whole sphere), and the sparse bright set adds only to
//! the numerator, with its exact texel solid angles.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernels"
)]

use crate::backend::cpu::cube_from_directions;
use crate::backend::cpu::reference::area_resample_masked;
use crate::bake::fast::{FastLevel, FastPlan};
use crate::bake::plan::SpecularLevel;
use crate::math::direction::{equirect_texel_direction, CubeFace};
use crate::math::solid_angle::{cube_texel_solid_angle, equirect_texel_solid_angle};
use crate::texture::equirect::LUMINANCE;
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;

/// A source texel: direction, radiance, solid angle (sr).
#[derive(Clone, Copy, Debug)]
pub struct SourceTexel {
    /// Unit direction of the texel centre.
    pub dir: DVec3,
    /// Radiance, RGB.
    pub radiance: [f64; 3],
    /// Solid angle.
    pub omega: f64,
}

/// The box-filtered source cubes, largest first, each as texels in memory order.
#[derive(Clone, Debug)]
pub struct SourcePyramid {
    levels: Vec<(u32, Vec<SourceTexel>)>,
}

impl SourcePyramid {
    /// The pyramid of `probe` with the `sparse` texels black, its top at `size`: the
    /// exact area resample, then 2 x 2 merges weighted by their exact solid angles (so
    /// every level is the box filter of the probe over its own texels), down to 8.
    #[must_use]
    pub fn new(probe: &Equirect, sparse: &[bool], size: u32) -> Self {
        let (_, rest) = area_resample_masked(probe, size, Some(sparse));
        Self::from_cube(&rest.unwrap_or_else(|| Cubemap::new(size)), size)
    }

    /// The pyramid of the box-filtered source `top`, merged down until its top is at most
    /// `max_size` (the larger levels are not kept), then to 8.
    #[must_use]
    pub fn from_cube(top: &Cubemap, max_size: u32) -> Self {
        let to_texels = |c: &Cubemap| -> Vec<SourceTexel> {
            Cubemap::texel_directions(c.size)
                .zip(&c.texels)
                .map(|((_, i, j, d), t)| SourceTexel {
                    dir: d,
                    radiance: t.map(f64::from),
                    omega: cube_texel_solid_angle(i, j, c.size),
                })
                .collect()
        };
        let mut levels = Vec::new();
        let mut cube = top.clone();
        loop {
            if cube.size <= max_size.max(8) {
                levels.push((cube.size, to_texels(&cube)));
            }
            if cube.size <= 8 {
                break;
            }
            cube = merge_2x2(&cube);
        }
        SourcePyramid { levels }
    }

    /// The level of face size `size`.
    #[must_use]
    pub fn level(&self, size: u32) -> &[SourceTexel] {
        let top = self.levels[0].0;
        let k = (top / size.clamp(8, top)).trailing_zeros() as usize;
        &self.levels[k.min(self.levels.len() - 1)].1
    }
}

/// One 2 x 2 merge of a cube, weighted by the exact texel solid angles (the box filter
/// of the same probe over the larger texels).
fn merge_2x2(c: &Cubemap) -> Cubemap {
    let (n, m) = (c.size, c.size / 2);
    let mut out = Cubemap::new(m);
    for face in CubeFace::ALL {
        for j in 0..m {
            for i in 0..m {
                let mut rad = [0.0f64; 3];
                let mut omega = 0.0;
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (ii, jj) = (2 * i + di, 2 * j + dj);
                    let w = cube_texel_solid_angle(ii, jj, n);
                    let t = c.get(face, ii, jj);
                    for ch in 0..3 {
                        rad[ch] += f64::from(t[ch]) * w;
                    }
                    omega += w;
                }
                let k = out.index(face, i, j);
                out.texels[k] = rad.map(|v| (v / omega) as f32);
            }
        }
    }
    out
}

/// Picks the brightest texels (luminance above `plan.sun_ratio` times the probe's
/// solid-angle-weighted mean, at most `plan.max_sun_texels` of them): returns a mask of
/// them over the probe (for the source, where they count as black) and the sparse set
/// itself, summed exactly.
#[must_use]
pub fn split_sun(probe: &Equirect, plan: &FastPlan) -> (Vec<bool>, Vec<SourceTexel>) {
    let (w, h) = (probe.width, probe.height);
    let lum = |t: &[f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let mut mean = 0.0;
    for y in 0..h {
        let dw = equirect_texel_solid_angle(y, w, h);
        for x in 0..w {
            mean += lum(&probe.texels[(y * w + x) as usize]) * dw;
        }
    }
    mean /= 4.0 * std::f64::consts::PI;
    let threshold = plan.sun_ratio * mean;
    let mut bright: Vec<(f64, usize)> = probe
        .texels
        .iter()
        .enumerate()
        .map(|(k, t)| (lum(t), k))
        .filter(|(l, _)| *l > threshold && *l > 0.0)
        .collect();
    // Brightest first; ties by index, so the set never depends on sort stability.
    bright.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    bright.truncate(plan.max_sun_texels);
    let mut mask = vec![false; probe.texels.len()];
    let sun = bright
        .iter()
        .map(|&(_, k)| {
            let (x, y) = (k as u32 % w, k as u32 / w);
            mask[k] = true;
            SourceTexel {
                dir: equirect_texel_direction(x, y, w, h),
                radiance: probe.texels[k].map(f64::from),
                omega: equirect_texel_solid_angle(y, w, h),
            }
        })
        .collect();
    (mask, sun)
}

/// The GGX kernel K(mu) = D(h) mu for mu = R.l > 0, else 0. With (R.h)^2 = (1 + mu)/2
/// the NDF's denominator (1 - (n.h)^2) + alpha^2 (n.h)^2 is (1 - mu)/2 + alpha^2 (1 + mu)/2:
/// no square root, and no cancellation near mu = 1 (`math::brdf::d_ggx` in other terms).
#[inline]
fn ggx_kernel(mu: f64, alpha: f64) -> f64 {
    if mu <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let denom = 0.5 * ((1.0 - mu) + a2 * (1.0 + mu));
    a2 / (std::f64::consts::PI * denom * denom) * mu
}

/// One specular mip >= 1 by the fast plan.
#[must_use]
pub fn prefilter_level(
    pyramid: &SourcePyramid,
    sun: &[SourceTexel],
    level: &SpecularLevel,
    fast: &FastLevel,
) -> Cubemap {
    let near = pyramid.level(fast.near_size);
    let far = pyramid.level(fast.far_size);
    let (n_near, n_far) = (fast.near_size.clamp(8, u32::MAX), fast.far_size);
    let f = (n_near / n_far).max(1);
    let alpha = level.alpha;
    cube_from_directions(level.size, |r| {
        let mut num = [0.0f64; 3];
        let mut den = 0.0f64;
        let mut add = |t: &SourceTexel| {
            let w = ggx_kernel(r.dot(t.dir), alpha) * t.omega;
            if w > 0.0 {
                den += w;
                for c in 0..3 {
                    num[c] += t.radiance[c] * w;
                }
            }
        };
        for (k, c) in far.iter().enumerate() {
            if fast.cone_cos > -1.0 && r.dot(c.dir) < fast.cone_cos {
                add(c);
                continue;
            }
            // Inside the cone: the coarse texel's f x f children at the near level.
            let face = k as u32 / (n_far * n_far);
            let (ii, jj) = (k as u32 % n_far, (k as u32 / n_far) % n_far);
            for dj in 0..f {
                let row = (face * n_near + jj * f + dj) * n_near + ii * f;
                for di in 0..f {
                    add(&near[(row + di) as usize]);
                }
            }
        }
        for s in sun {
            let w = ggx_kernel(r.dot(s.dir), alpha) * s.omega;
            for c in 0..3 {
                num[c] += s.radiance[c] * w;
            }
        }
        if den > 0.0 {
            num.map(|v| v / den)
        } else {
            [0.0; 3]
        }
    })
}

/// Irradiance by the fast plan: the clamped cosine over the whole remainder at
/// `plan.irradiance_source`, plus the sparse set, normalised by the remainder's weight.
#[must_use]
pub fn irradiance(
    pyramid: &SourcePyramid,
    sun: &[SourceTexel],
    size: u32,
    plan: &FastPlan,
) -> Cubemap {
    let src = pyramid.level(plan.irradiance_source);
    cube_from_directions(size, |n| {
        let mut num = [0.0f64; 3];
        let mut den = 0.0;
        for t in src {
            let w = n.dot(t.dir).max(0.0) * t.omega;
            den += w;
            for c in 0..3 {
                num[c] += t.radiance[c] * w;
            }
        }
        for s in sun {
            let w = n.dot(s.dir).max(0.0) * s.omega;
            for c in 0..3 {
                num[c] += s.radiance[c] * w;
            }
        }
        num.map(|v| v / den)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_matches_the_ndf_of_the_half_vector() {
        for alpha in [1e-3, 0.0625, 0.5, 1.0] {
            for mu in [1e-6, 0.1, 0.5, 0.99, 1.0] {
                let want = crate::math::brdf::d_ggx(((1.0 + mu) * 0.5f64).sqrt(), alpha) * mu;
                let got = ggx_kernel(mu, alpha);
                assert!(
                    (got / want - 1.0).abs() < 1e-9,
                    "alpha={alpha} mu={mu}: {got} vs {want}"
                );
            }
            assert_eq!(ggx_kernel(-0.1, alpha), 0.0);
        }
    }
}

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

use crate::backend::cpu::reference::area_resample_masked;
use crate::bake::fast::{
    index_runs, source_index, tiles_per_side, AreaRule, FastLevel, FastPlan, TILE,
};
use crate::bake::plan::SpecularLevel;
use crate::math::direction::{cube_texel_direction, equirect_texel_direction, CubeFace};
use crate::math::solid_angle::{cube_texel_solid_angle, equirect_texel_solid_angle};
use crate::texture::equirect::LUMINANCE;
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;

/// A set of source texels as f32 structure-of-arrays (the layout the WGSL kernels read
/// too): unit direction, radiance times solid angle, solid angle (sr). A cube level is in
/// `bake::fast::source_index` order; the sparse set in brightness order.
#[derive(Clone, Debug, Default)]
pub struct SourceSet {
    /// Face size of a cube level; 0 for the sparse set.
    pub size: u32,
    /// Direction components.
    pub dir: [Vec<f32>; 3],
    /// Radiance x solid angle, RGB.
    pub weighted: [Vec<f32>; 3],
    /// Solid angle.
    pub omega: Vec<f32>,
}

impl SourceSet {
    /// Number of texels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    fn push(&mut self, dir: DVec3, radiance: [f64; 3], omega: f64) {
        for (c, v) in self.dir.iter_mut().zip(dir.to_array()) {
            c.push(v as f32);
        }
        for (c, v) in self.weighted.iter_mut().zip(radiance) {
            c.push((v * omega) as f32);
        }
        self.omega.push(omega as f32);
    }

    /// The texels of a box-filtered cube level, in `source_index` order.
    fn from_cube(c: &Cubemap) -> Self {
        let n = c.size;
        let count = 6 * (n * n) as usize;
        let mut order = vec![(0usize, 0u32, 0u32); count];
        for face in CubeFace::ALL {
            for j in 0..n {
                for i in 0..n {
                    order[source_index(face.index(), i, j, n)] = (face.index(), i, j);
                }
            }
        }
        let mut set = SourceSet {
            size: n,
            ..SourceSet::default()
        };
        for (f, i, j) in order {
            let face = CubeFace::ALL[f];
            let t = c.get(face, i, j);
            set.push(
                cube_texel_direction(face, i, j, n),
                t.map(f64::from),
                cube_texel_solid_angle(i, j, n),
            );
        }
        set
    }
}

/// The box-filtered source cubes, largest first.
#[derive(Clone, Debug)]
pub struct SourcePyramid {
    levels: Vec<SourceSet>,
}

impl SourcePyramid {
    /// The pyramid of `probe` with the `sparse` texels black, its top at `size`: the
    /// exact area resample, then 2 x 2 merges weighted by their exact solid angles (so
    /// every level is the box filter of the probe over its own texels), down to 8.
    #[must_use]
    pub fn new(probe: &Equirect, sparse: &[bool], size: u32) -> Self {
        let (_, rest) = area_resample_masked(probe, size, Some(sparse), AreaRule::DEFAULT);
        Self::from_cube(&rest.unwrap_or_else(|| Cubemap::new(size)), size)
    }

    /// The pyramid of the box-filtered source `top`, merged down until its top is at most
    /// `max_size` (the larger levels are not kept), then to 8.
    #[must_use]
    pub fn from_cube(top: &Cubemap, max_size: u32) -> Self {
        let mut levels = Vec::new();
        let mut cube = top.clone();
        loop {
            if cube.size <= max_size.max(8) {
                levels.push(SourceSet::from_cube(&cube));
            }
            if cube.size <= 8 {
                break;
            }
            cube = merge_2x2(&cube);
        }
        SourcePyramid { levels }
    }

    /// Every level, largest first.
    #[must_use]
    pub fn levels(&self) -> &[SourceSet] {
        &self.levels
    }

    /// Index into [`SourcePyramid::levels`] of the level of face size `size` (clamped to
    /// the sizes kept); the GPU's resident copy is in the same order.
    #[must_use]
    pub fn level_index(&self, size: u32) -> usize {
        let top = self.levels[0].size;
        let k = (top / size.clamp(8, top)).trailing_zeros() as usize;
        k.min(self.levels.len() - 1)
    }

    /// The level of face size `size`.
    #[must_use]
    pub fn level(&self, size: u32) -> &SourceSet {
        &self.levels[self.level_index(size)]
    }

    /// Near-level texels per far-level texel of a mip's split (f^2), from the sizes the
    /// pyramid actually holds.
    #[must_use]
    pub fn children(&self, fast: &FastLevel) -> u32 {
        let (near, far) = (
            self.level(fast.near_size).size,
            self.level(fast.far_size).size,
        );
        (near / far.max(1)).max(1).pow(2)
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
pub fn split_sun(probe: &Equirect, plan: &FastPlan) -> (Vec<bool>, SourceSet) {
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
    let mut sun = SourceSet::default();
    for &(_, k) in &bright {
        let (x, y) = (k as u32 % w, k as u32 / w);
        mask[k] = true;
        sun.push(
            equirect_texel_direction(x, y, w, h),
            probe.texels[k].map(f64::from),
            equirect_texel_solid_angle(y, w, h),
        );
    }
    (mask, sun)
}

/// Lanes of the vector loops (8 f32: two SSE registers, one AVX register).
const LANES: usize = 8;

/// Per-lane partial sums: kernel-weighted solid angle and radiance.
#[derive(Clone, Copy, Default)]
struct Acc {
    den: [f32; LANES],
    num: [[f32; LANES]; 3],
}

impl Acc {
    /// The lanes summed in a fixed order, in f64.
    fn total(&self) -> (f64, [f64; 3]) {
        let sum = |l: &[f32; LANES]| l.iter().map(|&v| f64::from(v)).sum::<f64>();
        (sum(&self.den), self.num.each_ref().map(sum))
    }
}

/// The kernel of both sums, K = max(mu, 0) / (a2 + c q)^2, with q = 1 - mu = |r - l|^2 / 2
/// for unit r and l (no cancellation near mu = 1, where the GGX lobe's peak is).
/// For GGX with (R.h)^2 = (1 + mu) / 2 the NDF's denominator (1 - (n.h)^2) + alpha^2
/// (n.h)^2 is a2 + q (1 - a2) / 2 with a2 = alpha^2, so c = (1 - a2) / 2; the constant
/// factor alpha^2 / pi cancels between numerator and denominator. With a2 = 1, c = 0 the
/// kernel is the clamped cosine of the irradiance.
#[derive(Clone, Copy)]
struct Kernel {
    r: [f32; 3],
    a2: f32,
    c: f32,
}

impl Kernel {
    #[inline(always)]
    fn weight(&self, x: f32, y: f32, z: f32) -> f32 {
        let (dx, dy, dz) = (self.r[0] - x, self.r[1] - y, self.r[2] - z);
        let q = 0.5 * (dx * dx + dy * dy + dz * dz);
        let t = self.a2 + self.c * q;
        (1.0 - q).max(0.0) / (t * t)
    }

    /// Adds `src[lo..hi]` (weights times `mask`, when `MASKED`) into `acc`: whole chunks
    /// lane by lane, the rest into the first lanes, so the order is fixed per texel.
    #[inline(always)]
    fn sum<const MASKED: bool>(
        &self,
        src: &SourceSet,
        lo: usize,
        hi: usize,
        mask: &[f32],
        acc: &mut Acc,
    ) {
        const ZERO: [f32; LANES] = [0.0; LANES];
        // Fixed-size views keep the lane loop free of bounds checks, so it vectorises.
        let chunk = |v: &[f32], k: usize| -> [f32; LANES] {
            v.get(k..k + LANES)
                .and_then(|c| <[f32; LANES]>::try_from(c).ok())
                .unwrap_or(ZERO)
        };
        let n = hi - lo;
        let whole = lo + n - n % LANES;
        let mut k = lo;
        while k < whole {
            let (x, y, z) = (
                chunk(&src.dir[0], k),
                chunk(&src.dir[1], k),
                chunk(&src.dir[2], k),
            );
            let w = chunk(&src.omega, k);
            let (r, g, b) = (
                chunk(&src.weighted[0], k),
                chunk(&src.weighted[1], k),
                chunk(&src.weighted[2], k),
            );
            let m = if MASKED { chunk(mask, k) } else { ZERO };
            for l in 0..LANES {
                let mut kw = self.weight(x[l], y[l], z[l]);
                if MASKED {
                    kw *= m[l];
                }
                acc.den[l] += kw * w[l];
                acc.num[0][l] += kw * r[l];
                acc.num[1][l] += kw * g[l];
                acc.num[2][l] += kw * b[l];
            }
            k += LANES;
        }
        for (l, i) in (whole..hi).enumerate() {
            let mut kw = self.weight(src.dir[0][i], src.dir[1][i], src.dir[2][i]);
            if MASKED {
                kw *= mask[i];
            }
            acc.den[l] += kw * src.omega[i];
            for c in 0..3 {
                acc.num[c][l] += kw * src.weighted[c][i];
            }
        }
    }
}

/// Runs the tile kernel `f(tile index, unit texel directions in row order)` over every
/// output tile of a cube of `size` in parallel and assembles the cube.
fn cube_from_tiles(size: u32, f: impl Fn(usize, &[[f32; 3]]) -> Vec<[f32; 3]> + Sync) -> Cubemap {
    use rayon::prelude::*;
    let t = TILE.min(size);
    let per_side = tiles_per_side(size);
    let tiles: Vec<Vec<[f32; 3]>> = (0..6 * per_side * per_side)
        .into_par_iter()
        .map(|k| {
            let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
            let (ti, tj) = (k % per_side, (k / per_side) % per_side);
            let dirs: Vec<[f32; 3]> = (0..t * t)
                .map(|e| {
                    let d = cube_texel_direction(face, ti * t + e % t, tj * t + e / t, size);
                    d.to_array().map(|v| v as f32)
                })
                .collect();
            f(k as usize, &dirs)
        })
        .collect();
    let mut cube = Cubemap::new(size);
    for (k, tile) in tiles.iter().enumerate() {
        let k = k as u32;
        let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
        let (ti, tj) = (k % per_side, (k / per_side) % per_side);
        for (e, v) in tile.iter().enumerate() {
            let e = e as u32;
            let idx = cube.index(face, ti * t + e % t, tj * t + e / t);
            cube.texels[idx] = *v;
        }
    }
    cube
}

/// num / den of a texel's sums (the sparse set adds to the numerator only).
fn resolve(main: &Acc, sparse: &Acc) -> [f32; 3] {
    let (den, num) = main.total();
    let (_, extra) = sparse.total();
    if den > 0.0 {
        std::array::from_fn(|c| ((num[c] + extra[c]) / den) as f32)
    } else {
        [0.0; 3]
    }
}

/// One specular mip >= 1 by the fast plan.
#[must_use]
pub fn prefilter_level(
    pyramid: &SourcePyramid,
    sun: &SourceSet,
    level: &SpecularLevel,
    fast: &FastLevel,
) -> Cubemap {
    let near = pyramid.level(fast.near_size);
    let far = pyramid.level(fast.far_size);
    let children = pyramid.children(fast) as usize;
    let sets = fast.tile_near_sets(level.size);
    let a2 = (level.alpha * level.alpha) as f32;
    cube_from_tiles(level.size, |tile, dirs| {
        // Far: every coarse texel outside the tile's near set. Near: the children of the
        // coarse texels in it, which are consecutive runs in the Morton layout.
        let mut mask = vec![1.0f32; far.len()];
        for &c in &sets[tile] {
            mask[c as usize] = 0.0;
        }
        let runs: Vec<(usize, usize)> = index_runs(&sets[tile])
            .iter()
            .map(|r| (r[0] as usize * children, r[1] as usize * children))
            .collect();
        let far_mask = (sets[tile].len() < far.len()).then_some(&mask[..]);
        dirs.iter()
            .map(|&r| {
                let kernel = Kernel {
                    r,
                    a2,
                    c: 0.5 * (1.0 - a2),
                };
                let mut acc = Acc::default();
                if let Some(m) = far_mask {
                    kernel.sum::<true>(far, 0, far.len(), m, &mut acc);
                }
                for &(lo, hi) in &runs {
                    kernel.sum::<false>(near, lo, hi, &[], &mut acc);
                }
                let mut extra = Acc::default();
                kernel.sum::<false>(sun, 0, sun.len(), &[], &mut extra);
                resolve(&acc, &extra)
            })
            .collect()
    })
}

/// Irradiance by the fast plan: the clamped cosine over the whole remainder at
/// `plan.irradiance_source`, plus the sparse set, normalised by the remainder's weight.
#[must_use]
pub fn irradiance(pyramid: &SourcePyramid, sun: &SourceSet, size: u32, plan: &FastPlan) -> Cubemap {
    let src = pyramid.level(plan.irradiance_source);
    cube_from_tiles(size, |_, dirs| {
        dirs.iter()
            .map(|&r| {
                let kernel = Kernel { r, a2: 1.0, c: 0.0 };
                let mut acc = Acc::default();
                kernel.sum::<false>(src, 0, src.len(), &[], &mut acc);
                let mut extra = Acc::default();
                kernel.sum::<false>(sun, 0, sun.len(), &[], &mut extra);
                resolve(&acc, &extra)
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_is_the_ndf_of_the_half_vector_up_to_a_constant() {
        for alpha in [1e-2f64, 0.0625, 0.5, 1.0] {
            let a2 = alpha * alpha;
            let kernel = Kernel {
                r: [0.0, 0.0, 1.0],
                a2: a2 as f32,
                c: (0.5 * (1.0 - a2)) as f32,
            };
            for mu in [1e-3f64, 0.1, 0.5, 0.99, 1.0] {
                let l = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
                let want = crate::math::brdf::d_ggx(((1.0 + mu) * 0.5f64).sqrt(), alpha)
                    * mu
                    * std::f64::consts::PI
                    / a2;
                let got = f64::from(kernel.weight(l.x as f32, l.y as f32, l.z as f32));
                assert!(
                    (got / want - 1.0).abs() < 1e-4,
                    "alpha={alpha} mu={mu}: {got} vs {want}"
                );
            }
            assert_eq!(kernel.weight(0.0, 0.99f32.sqrt(), -0.1), 0.0);
        }
    }
}

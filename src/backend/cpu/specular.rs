//! The fast specular prefilter and irradiance (plan in `plan::fast`).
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

use crate::backend::cpu::resample::area_resample_masked;
use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::fast::{tiles_per_side, AreaRule, FastLevel, FastPlan, KernelCut, TILE};
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::plan::sparse::SparseTree;
use crate::plan::specular::SpecularLevel;
use crate::texture::{Cubemap, Equirect};

/// The pyramid of `probe` with the `sparse` texels black, its top at `size`: the exact
/// area resample, then 2 x 2 merges weighted by their exact solid angles (so every level
/// is the box filter of the probe over its own texels), down to 8.
#[must_use]
pub fn source_pyramid(probe: &Equirect, sparse: &[bool], size: u32) -> SourcePyramid {
    let (_, rest) = area_resample_masked(probe, size, Some(sparse), AreaRule::DEFAULT);
    SourcePyramid::from_cube(&rest.unwrap_or_else(|| Cubemap::new(size)), size)
}

/// Lanes of the vector loops (8 f32: two SSE registers, one AVX register).
const LANES: usize = 8;

/// The CPU's widest vector unit the kernels use (AVX2 where there is one, else the
/// build's baseline, SSE2 on x86-64), detected once. The kernels are plain Rust over
/// `LANES` lanes compiled once per unit (`pulp` dispatches to the copy built for it):
/// every lane does the same IEEE operations in the same order on every unit (Rust
/// never fuses a multiply and an add), so the bytes do not depend on the machine.
pub static VECTOR_UNIT: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);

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

    /// [`Kernel::weight`] of a texel of spread `m2`, its clamp taken as the texel's mean
    /// (`plan::source::horizon_ramp`, with 1 - mu^2 = q (2 - q)).
    #[inline(always)]
    fn weight_spread(&self, x: f32, y: f32, z: f32, m2: f32) -> f32 {
        let (dx, dy, dz) = (self.r[0] - x, self.r[1] - y, self.r[2] - z);
        let q = 0.5 * (dx * dx + dy * dy + dz * dz);
        let t = self.a2 + self.c * q;
        let e2 = 1.5 * m2 * q * (2.0 - q);
        crate::plan::source::horizon_ramp(1.0 - q, e2) / (t * t)
    }

    /// Adds `src[lo..hi]` into `acc`: whole chunks lane by lane, the rest into the first
    /// lanes, so the order is fixed per texel.
    #[inline(always)]
    fn sum<const SPREAD: bool>(&self, src: &SourceSet, lo: usize, hi: usize, acc: &mut Acc) {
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
            let m2 = if SPREAD { chunk(&src.spread, k) } else { ZERO };
            for l in 0..LANES {
                let kw = if SPREAD {
                    self.weight_spread(x[l], y[l], z[l], m2[l])
                } else {
                    self.weight(x[l], y[l], z[l])
                };
                acc.den[l] += kw * w[l];
                acc.num[0][l] += kw * r[l];
                acc.num[1][l] += kw * g[l];
                acc.num[2][l] += kw * b[l];
            }
            k += LANES;
        }
        for (l, i) in (whole..hi).enumerate() {
            let (x, y, z) = (src.dir[0][i], src.dir[1][i], src.dir[2][i]);
            let kw = match src.spread.get(i) {
                Some(&m2) if SPREAD => self.weight_spread(x, y, z, m2),
                _ => self.weight(x, y, z),
            };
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

/// A texel's value from its sums: the pyramid's num / den plus the sparse set's sum over
/// the kernel's exact integral (`KernelCut::sparse_norm`).
fn resolve(main: &Acc, sparse: &Acc, sparse_norm: f32) -> [f32; 3] {
    let (den, num) = main.total();
    let (_, extra) = sparse.total();
    let norm = f64::from(sparse_norm);
    std::array::from_fn(|c| {
        let own = if den > 0.0 { num[c] / den } else { 0.0 };
        (own + extra[c] * norm) as f32
    })
}

/// The texels of `runs` of `set`, in run order, as one set.
pub(super) fn gather(set: &SourceSet, runs: &[[u32; 2]]) -> SourceSet {
    let mut out = SourceSet::default();
    for &[lo, hi] in runs {
        let (lo, hi) = (lo as usize, hi as usize);
        for c in 0..3 {
            out.dir[c].extend_from_slice(&set.dir[c][lo..hi]);
            out.weighted[c].extend_from_slice(&set.weighted[c][lo..hi]);
        }
        out.omega.extend_from_slice(&set.omega[lo..hi]);
        if let Some(s) = set.spread.get(lo..hi) {
            out.spread.extend_from_slice(s);
        }
    }
    out
}

/// One tile's sums: every texel of `dirs` over the tile's pyramid texels `source` and
/// its sparse terms `bright` (each gathered into one set), compiled once per vector unit
/// ([`VECTOR_UNIT`]).
struct TileSum<'a> {
    dirs: &'a [[f32; 3]],
    source: &'a SourceSet,
    bright: &'a SourceSet,
    a2: f32,
    c: f32,
    sparse_norm: f32,
}

impl pulp::WithSimd for TileSum<'_> {
    type Output = Vec<[f32; 3]>;

    // Inlined into each unit's copy, with the sums below it (plain loops: an iterator
    // adapter's fold would be a function of its own, built for the baseline only).
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        let mut out = Vec::with_capacity(self.dirs.len());
        for &r in self.dirs {
            let kernel = Kernel {
                r,
                a2: self.a2,
                c: self.c,
            };
            let mut acc = Acc::default();
            kernel.sum::<false>(self.source, 0, self.source.len(), &mut acc);
            let mut extra = Acc::default();
            kernel.sum::<true>(self.bright, 0, self.bright.len(), &mut extra);
            out.push(resolve(&acc, &extra, self.sparse_norm));
        }
        out
    }
}

/// Sums every tile's runs of the pyramid and of the sparse tree (`cut`) into a cube.
#[must_use]
pub fn sum_cut(pyramid: &SourcePyramid, sparse: &SparseTree, cut: &KernelCut) -> Cubemap {
    cube_from_tiles(cut.size, |tile, dirs| {
        // A tile's cuts are many short runs (the far rings' coarse texels, the cells'
        // aggregates, leaves of <= 8 texels): gathered once per tile into one set each,
        // its 64 texels sum them 8 lanes at a time instead of one by one in every run's
        // remainder. The order (runs in plan order) is fixed, as the sums' order.
        let source = gather(pyramid.all(), cut.pyramid.of_tile(tile));
        let bright = gather(&sparse.set, cut.sparse.of_tile(tile));
        VECTOR_UNIT.dispatch(TileSum {
            dirs,
            source: &source,
            bright: &bright,
            a2: cut.a2,
            c: cut.c,
            sparse_norm: cut.sparse_norm,
        })
    })
}

/// [`sum_cut`] for the tiles `tiles` (ascending) alone, written into `cube` (the other
/// tiles' texels kept): the certificate's second sums (`plan::certify`).
#[must_use]
pub fn sum_cut_tiles(
    pyramid: &SourcePyramid,
    sparse: &SparseTree,
    cut: &KernelCut,
    tiles: &[u32],
    mut cube: Cubemap,
) -> Cubemap {
    use rayon::prelude::*;
    let size = cut.size;
    let t = TILE.min(size);
    let per_side = tiles_per_side(size);
    let sums: Vec<Vec<[f32; 3]>> = tiles
        .par_iter()
        .map(|&k| {
            let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
            let (ti, tj) = (k % per_side, (k / per_side) % per_side);
            let dirs: Vec<[f32; 3]> = (0..t * t)
                .map(|e| {
                    let d = cube_texel_direction(face, ti * t + e % t, tj * t + e / t, size);
                    d.to_array().map(|v| v as f32)
                })
                .collect();
            let source = gather(pyramid.all(), cut.pyramid.of_tile(k as usize));
            let bright = gather(&sparse.set, cut.sparse.of_tile(k as usize));
            VECTOR_UNIT.dispatch(TileSum {
                dirs: &dirs,
                source: &source,
                bright: &bright,
                a2: cut.a2,
                c: cut.c,
                sparse_norm: cut.sparse_norm,
            })
        })
        .collect();
    for (&k, tile) in tiles.iter().zip(&sums) {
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

/// One specular mip >= 1 by the fast plan ([`KernelCut::specular`]).
#[must_use]
pub fn prefilter_level(
    pyramid: &SourcePyramid,
    sparse: &SparseTree,
    level: &SpecularLevel,
    fast: &FastLevel,
) -> Cubemap {
    let cut = KernelCut::specular(level, fast, pyramid, sparse);
    sum_cut(pyramid, sparse, &cut)
}

/// Irradiance by the fast plan ([`KernelCut::irradiance`]): the clamped cosine over the
/// hemisphere of the remainder at `plan.irradiance_source`, plus the sparse set,
/// normalised by the remainder's weight.
#[must_use]
pub fn irradiance(
    pyramid: &SourcePyramid,
    sparse: &SparseTree,
    size: u32,
    plan: &FastPlan,
) -> Cubemap {
    let cut = KernelCut::irradiance(size, plan, pyramid, sparse);
    sum_cut(pyramid, sparse, &cut)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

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

//! The Charlie (sheen) prefilter on the CPU (plan and derivation in `plan::charlie`;
//! the GPU twin is `shaders/charlie.wgsl`). f32 arithmetic; the lobes' sums in lanes
//! with a branch-free power (`fastpow`), so the two backends differ only in rounding.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernel"
)]

use super::fastpow;
use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::charlie::{frame, kernel_norm, CharlieLevel, CharliePart, RingCell, RING_RESEED};
use crate::plan::fast::{tiles_per_side, TileRuns, TILE};
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::texture::Cubemap;
use rayon::prelude::*;

/// Index into a [`Cubemap`] of face size `n` (face-major, row-major) of the texel that
/// `d` falls in (the Vulkan face-selection rule of `math::direction::direction_to_cube`,
/// in f32 as the WGSL kernel does it).
#[must_use]
pub fn lookup_index(d: [f32; 3], n: u32) -> usize {
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if d[0] >= 0.0 {
            (0, -d[2], -d[1], ax)
        } else {
            (1, d[2], -d[1], ax)
        }
    } else if ay >= az {
        if d[1] >= 0.0 {
            (2, d[0], d[2], ay)
        } else {
            (3, d[0], -d[2], ay)
        }
    } else if d[2] >= 0.0 {
        (4, d[0], -d[1], az)
    } else {
        (5, -d[0], -d[1], az)
    };
    let nf = n as f32;
    let idx = |c: f32| (((c / ma + 1.0) * 0.5 * nf).floor().max(0.0) as u32).min(n - 1);
    ((face * n + idx(tc)) * n + idx(sc)) as usize
}

/// Lanes of the lobes' sums: each lane accumulates its own partial sums (in a fixed
/// order, so the result does not depend on the thread count), which lets the loop
/// vectorise; the lanes are added at the end.
const LANES: usize = 8;

/// K(mu) of `plan::charlie::kernel_unnormalised` with the branch-free power
/// (`fastpow`), so that a loop over lanes vectorises.
#[inline(always)]
fn kernel_lane(mu: f32, half_k: f32) -> f32 {
    let w = mu * fastpow::powf(1.0 - mu, half_k);
    if mu > 0.0 {
        w
    } else {
        0.0
    }
}

/// Adds K(r . l) x (weighted, omega) of `set`'s texels `lo..hi` into the lanes
/// (`omega` skipped when `den` is `None`: the sparse set adds to the numerator only).
fn accumulate(
    set: &SourceSet,
    (lo, hi): (usize, usize),
    r: [f32; 3],
    half_k: f32,
    num: &mut [[f32; LANES]; 3],
    mut den: Option<&mut [f32; LANES]>,
) {
    // Full chunks straight from the slices (so the lanes vectorise), then the run's
    // tail with the missing lanes weighted 0.
    let full = lo + (hi - lo) / LANES * LANES;
    let mut k = lo;
    while k < full {
        let lane = |v: &[f32]| -> [f32; LANES] {
            let mut a = [0.0f32; LANES];
            a.copy_from_slice(&v[k..k + LANES]);
            a
        };
        chunk(set, r, half_k, num, den.as_deref_mut(), lane);
        k += LANES;
    }
    if full < hi {
        let lane = |v: &[f32]| -> [f32; LANES] {
            let mut a = [0.0f32; LANES];
            a[..hi - full].copy_from_slice(&v[full..hi]);
            a
        };
        chunk(set, r, half_k, num, den, lane);
    }
}

/// One chunk of lanes of [`accumulate`], `lane` gathering a column's values.
#[inline(always)]
fn chunk(
    set: &SourceSet,
    r: [f32; 3],
    half_k: f32,
    num: &mut [[f32; LANES]; 3],
    den: Option<&mut [f32; LANES]>,
    lane: impl Fn(&[f32]) -> [f32; LANES],
) {
    let (dx, dy, dz) = (lane(&set.dir[0]), lane(&set.dir[1]), lane(&set.dir[2]));
    let mut w = [0.0f32; LANES];
    for l in 0..LANES {
        w[l] = kernel_lane(r[0] * dx[l] + r[1] * dy[l] + r[2] * dz[l], half_k);
    }
    for c in 0..3 {
        let wc = lane(&set.weighted[c]);
        for l in 0..LANES {
            num[c][l] += w[l] * wc[l];
        }
    }
    if let Some(den) = den {
        let om = lane(&set.omega);
        for l in 0..LANES {
            den[l] += w[l] * om[l];
        }
    }
}

/// One texel of a mip >= 1: the kernel-weighted mean over its tile's `runs` of the
/// pyramid's concatenated texels `all` (`CharlieLevel::tile_runs`), the sparse set
/// added to the numerator; with no runs (`CharliePart::Sun`) the denominator is the
/// kernel's exact normalisation.
#[must_use]
pub fn charlie_texel(
    all: &SourceSet,
    runs: &[[u32; 2]],
    sun: &SourceSet,
    level: &CharlieLevel,
    r: [f32; 3],
) -> [f32; 3] {
    if runs.is_empty() {
        let mut num = [[0.0f32; LANES]; 3];
        accumulate(sun, (0, sun.len()), r, level.half_k as f32, &mut num, None);
        let z = kernel_norm(level.half_k as f32);
        return num.map(|lanes| lanes.iter().sum::<f32>() / z);
    }
    let half_k = level.half_k as f32;
    let mut num = [[0.0f32; LANES]; 3];
    let mut den = [0.0f32; LANES];
    for &[lo, hi] in runs {
        accumulate(
            all,
            (lo as usize, hi as usize),
            r,
            half_k,
            &mut num,
            Some(&mut den),
        );
    }
    accumulate(sun, (0, sun.len()), r, half_k, &mut num, None);
    let den: f32 = den.iter().sum();
    num.map(|lanes| lanes.iter().sum::<f32>() / den)
}

/// The angle (radians) of the great circle {t cos a + b sin a} (t, b orthonormal) inside
/// `cell` (`plan::charlie`): each half-space p . d >= 0 holds on a half circle,
/// p . d(a) = B cos(a - beta), so a in [beta - pi/2, beta + pi/2]; the answer is the
/// length of the four half circles' overlap (one arc: the texel is convex).
#[must_use]
pub fn ring_arc(t: [f32; 3], b: [f32; 3], cell: &RingCell) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI, TAU};
    let dot = |p: [f32; 3], v: [f32; 3]| p[0] * v[0] + p[1] * v[1] + p[2] * v[2];
    let mut start = dot(cell.planes[0], b).atan2(dot(cell.planes[0], t)) - FRAC_PI_2;
    let mut len = PI;
    for p in &cell.planes[1..] {
        let h = dot(*p, b).atan2(dot(*p, t)) - FRAC_PI_2;
        // Where the half circle [h, h + pi] starts, measured from `start`.
        let delta = (h - start).rem_euclid(TAU);
        if delta < len {
            start = h;
            len = (len - delta).min(PI);
        } else {
            len = len.min(delta + PI - TAU);
        }
        if len <= 0.0 {
            return 0.0;
        }
    }
    len
}

/// One texel of mip 0: the mean of level 0 along the great circle perpendicular to `r`:
/// the rest (`rest`, level 0 without the sparse set) at `points` points (uniform in
/// azimuth, nearest texel; none for `CharliePart::Sun`), plus each ring cell's sparse
/// radiance times the circle's exact angle inside it over 2 pi.
#[must_use]
pub fn ring_texel(rest: &Cubemap, cells: &[RingCell], points: u32, r: [f32; 3]) -> [f32; 3] {
    let (t, b) = frame(r);
    let n = points;
    let step = std::f32::consts::TAU / n.max(1) as f32;
    // Point k at azimuth step (k + 1/2): each point's (sin, cos) from the last by one
    // rotation, re-seeded every RING_RESEED points (the drift stays ~1e-6 rad).
    let (ss, cs) = step.sin_cos();
    let (mut s, mut c) = (0.0f32, 1.0f32);
    let mut acc = [0.0f32; 3];
    for k in 0..n {
        if k % RING_RESEED == 0 {
            (s, c) = (step * (k as f32 + 0.5)).sin_cos();
        }
        let d = [0, 1, 2].map(|i| t[i] * c + b[i] * s);
        (s, c) = (s * cs + c * ss, c * cs - s * ss);
        let v = rest.texels[lookup_index(d, rest.size)];
        for ch in 0..3 {
            acc[ch] += v[ch];
        }
    }
    let mut out = acc.map(|v| v / n.max(1) as f32);
    for cell in cells {
        let m = r[0] * cell.centre[0] + r[1] * cell.centre[1] + r[2] * cell.centre[2];
        if m.abs() > cell.reach_sin {
            continue;
        }
        let w = ring_arc(t, b, cell) / std::f32::consts::TAU;
        for ch in 0..3 {
            out[ch] += w * cell.radiance[ch];
        }
    }
    out
}

/// Mip 0's rest ring (no cells) at the full size of `level` for the texels `list`
/// (indices into a cube of face `level.size`, face-major, row-major): the ridge
/// check's tiles (`plan::charlie::ridge_texels`). Each texel is independent.
#[must_use]
pub fn ring_list(rest: &Cubemap, level: &CharlieLevel, list: &[u32]) -> Vec<[f32; 3]> {
    let size = level.size;
    list.par_iter()
        .map(|&k| {
            let face = CubeFace::ALL[(k / (size * size)) as usize % 6];
            let (i, j) = (k % size, (k / size) % size);
            let d = cube_texel_direction(face, i, j, size).as_vec3().to_array();
            ring_texel(rest, &[], level.ring_points, d)
        })
        .collect()
}

/// The Charlie-prefiltered mip `level` from the sources (the pyramid without the sparse
/// set, and the sparse set) or, for mip 0, from `rest` (the probe without the sparse set
/// at the chain's top face) and the sparse set's `cells`; `part` of it
/// (`CharlieLevel::passes`). Each texel is independent (no thread-count dependence).
#[must_use]
pub fn prefilter_charlie(
    pyramid: &SourcePyramid,
    sun: &SourceSet,
    rest: &Cubemap,
    cells: &[RingCell],
    level: &CharlieLevel,
    part: CharliePart,
) -> Cubemap {
    let size = level.size;
    let no_sun = SourceSet::default();
    let sun = if part == CharliePart::Rest {
        &no_sun
    } else {
        sun
    };
    let cells = if part == CharliePart::Rest {
        &[][..]
    } else {
        cells
    };
    let points = if part == CharliePart::Sun {
        0
    } else {
        level.ring_points
    };
    let runs = if level.is_ring() || part == CharliePart::Sun {
        TileRuns::default()
    } else {
        level.tile_runs(pyramid.sizes())
    };

    let (t, per_side) = (TILE.min(size), tiles_per_side(size));
    let texels = (0..6 * size * size)
        .into_par_iter()
        .map(|k| {
            let f = k / (size * size);
            let face = CubeFace::ALL[f as usize];
            let (i, j) = (k % size, (k / size) % size);
            let d = cube_texel_direction(face, i, j, size).as_vec3().to_array();
            if level.is_ring() {
                ring_texel(rest, cells, points, d)
            } else {
                let [a, b] = runs
                    .tiles
                    .get(((f * per_side + j / t) * per_side + i / t) as usize)
                    .copied()
                    .unwrap_or([0, 0]);
                charlie_texel(
                    pyramid.all(),
                    &runs.runs[a as usize..b as usize],
                    sun,
                    level,
                    d,
                )
            }
        })
        .collect();
    Cubemap { size, texels }
}

//! The Charlie (sheen) prefilter on the CPU (plan and derivation in `plan::charlie`;
//! the GPU twin is `shaders/charlie.wgsl`). f32 arithmetic; the lobes' sums in lanes
//! with a branch-free power (`fastpow`), so the two backends differ only in rounding.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernel"
)]

use super::fastpow;
use super::specular::VECTOR_UNIT;
use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::charlie::{
    face_line, kernel_norm, ring_block, ring_cell_runs, CharlieLevel, CharliePart, RingCell,
    RingWalk,
};
use crate::plan::fast::{tiles_per_side, TileRuns, TILE};
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::plan::sparse::SparseTree;
use crate::texture::Cubemap;
use glam::Vec4;
use rayon::prelude::*;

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
#[inline(always)]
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

/// One texel of a mip >= 1: the kernel-weighted mean over `set` (its tile's runs of the
/// pyramid, `CharlieLevel::tile_runs`, gathered), the sparse set `sun` added to the
/// numerator.
#[must_use]
#[inline(always)]
pub fn charlie_texel(
    set: &SourceSet,
    sun: &SourceSet,
    level: &CharlieLevel,
    r: [f32; 3],
) -> [f32; 3] {
    let half_k = level.half_k as f32;
    let mut num = [[0.0f32; LANES]; 3];
    let mut den = [0.0f32; LANES];
    accumulate(set, (0, set.len()), r, half_k, &mut num, Some(&mut den));
    accumulate(sun, (0, sun.len()), r, half_k, &mut num, None);
    let den: f32 = den.iter().sum();
    num.map(|lanes| lanes.iter().sum::<f32>() / den)
}

/// One tile's texels of a mip >= 1 (`dirs`) over its gathered `set`: the whole texel
/// ([`charlie_texel`], with `sun`) or the sparse set's part alone ([`sun_texel`]),
/// compiled once per vector unit (`backend::cpu::specular::VECTOR_UNIT`: the same
/// operations in the same order on every unit, so the same bytes).
struct LobeTile<'a> {
    dirs: &'a [[f32; 3]],
    set: &'a SourceSet,
    sun: &'a SourceSet,
    level: &'a CharlieLevel,
    sun_alone: bool,
}

impl pulp::WithSimd for LobeTile<'_> {
    type Output = Vec<[f32; 3]>;

    // Inlined into each unit's copy, with the sums below it (a plain loop).
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        let mut out = Vec::with_capacity(self.dirs.len());
        for &d in self.dirs {
            out.push(if self.sun_alone {
                sun_texel(self.set, self.level, d)
            } else {
                charlie_texel(self.set, self.sun, self.level, d)
            });
        }
        out
    }
}

/// The sparse set's part alone of a texel of a mip >= 1: `set`'s texels summed over the
/// kernel's exact normalisation (`plan::charlie::kernel_norm`).
#[must_use]
#[inline(always)]
pub fn sun_texel(set: &SourceSet, level: &CharlieLevel, r: [f32; 3]) -> [f32; 3] {
    let mut num = [[0.0f32; LANES]; 3];
    accumulate(set, (0, set.len()), r, level.half_k as f32, &mut num, None);
    let z = kernel_norm(level.half_k as f32);
    num.map(|lanes| lanes.iter().sum::<f32>() / z)
}

/// The angle (radians) of the great circle perpendicular to `r` inside `cell`
/// (`plan::charlie`), `m` = r . centre. The texel is a convex cone (four half-spaces
/// p . d >= 0), so the circle meets it in one arc, on the half of the circle towards the
/// centre. Parametrised there by tau = tan(delta), delta the angle from the centre's
/// projection c' = centre - m r along the circle, each half-space reads A + B tau >= 0 with
/// A = p . c' and B = p . (r x centre) (both times |c'|, which cancels): a bound on tau
/// from below where B > 0, from above where B < 0. The arc is atan(hi) - atan(lo), one
/// atan2 (in place of one per half-space).
#[must_use]
pub fn ring_arc(r: [f32; 3], m: f32, cell: &RingCell) -> f32 {
    let c = cell.centre;
    let dot = |p: [f32; 3], v: [f32; 3]| p[0] * v[0] + p[1] * v[1] + p[2] * v[2];
    let w = [
        r[1] * c[2] - r[2] * c[1],
        r[2] * c[0] - r[0] * c[2],
        r[0] * c[1] - r[1] * c[0],
    ];
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    for p in &cell.planes {
        let (a, b) = (dot(*p, c) - m * dot(*p, r), dot(*p, w));
        if b > 0.0 {
            lo = lo.max(-a / b);
        } else if b < 0.0 {
            hi = hi.min(-a / b);
        } else if a < 0.0 {
            return 0.0;
        }
    }
    if hi <= lo {
        return 0.0;
    }
    // atan(hi) - atan(lo) in (0, pi); both are finite for a bounded cone.
    (hi - lo).atan2(1.0 + hi * lo)
}

/// The rest's mean along the great circle perpendicular to `r`: `walk` holds
/// `plan::charlie::ring_rest` of a cube of face n (per row the difference of its prefix
/// sums and the row's below); on each face the circle's line (`plan::charlie::face_line`)
/// is taken along the axis it is at most 45 deg to, row by row: between two row crossings
/// it lies in one row, where its integral is the difference of the row's antiderivative
/// at the crossings (exactly the texels' pieces, each column split between the at most two
/// rows it crosses). Summed along the line, each crossing's two reads telescope into one
/// (the rows' difference there), and the line's ends read the antiderivative itself; the
/// face's integral is weighted by 1 / |its larger coefficient| (derivation in
/// `plan::charlie`). The cost is one read per row crossed, at most one per column.
#[must_use]
pub fn ring_rest(walk: &RingWalk, r: [f32; 3]) -> [f32; 3] {
    let n = walk.size;
    let nf = n as f32;
    let (nu, stride, block) = (n as usize, n as usize + 1, ring_block(n as usize));
    let mut acc = Vec4::ZERO;
    for face in 0..6 {
        let [ro, ru, rv] = face_line(face, r);
        // Along a (rows of constant b) where |slope| = |ru / rv| <= 1, else along b, in
        // the transposed copy (`plan::charlie::ring_rest`).
        let (p, q, base) = if rv.abs() >= ru.abs() {
            (ru, rv, face * block)
        } else {
            (rv, ru, (6 + face) * block)
        };
        // The line is |ro| / |(ru, rv)| >= |ro| / (sqrt 2 |q|) from the face centre: past
        // the half-diagonal sqrt 2 (|ro| > 2 |q|) it misses the face.
        if ro.abs() > 2.0 * q.abs() {
            continue;
        }
        let m = -p / q;
        // Row coordinate y (0..n) at column coordinate x: y0 + m x.
        let y0 = 0.5 * nf * (1.0 - (ro - p) / q);
        let (mut xs, mut xe) = (0.0f32, nf);
        if m != 0.0 {
            let (a, b) = (-y0 / m, (nf - y0) / m);
            xs = xs.max(a.min(b));
            xe = xe.min(a.max(b));
        } else if !(0.0..=nf).contains(&y0) {
            continue;
        }
        if xs >= xe {
            continue;
        }
        let table = &walk.table[base..base + block];
        // (i32 rows and columns: one conversion instruction each way.)
        let top = n as i32 - 1;
        let row = |y: f32| (y as i32).clamp(0, top);
        // Row j of the table at x in [0, n], linearly interpolated.
        let lerp = |j: usize, x: f32| {
            let i = (x as i32).clamp(0, top);
            let at = j * stride + i as usize;
            let (lo, hi) = (Vec4::from(table[at]), Vec4::from(table[at + 1]));
            lo + (hi - lo) * (x - i as f32)
        };
        // Row j's antiderivative at an end of the line: 0 at x = 0, the row's total at
        // x = n, else the line enters or leaves through the bottom or the top edge, in
        // row 0 (whose differences are its prefix sums) or n - 1 (row n of the table).
        let end = |j: i32, x: f32| {
            if x <= 0.0 {
                Vec4::ZERO
            } else if x >= nf {
                Vec4::from(table[(nu + 1) * stride + j as usize])
            } else {
                lerp(if j == 0 { 0 } else { nu }, x)
            }
        };
        let (js, je) = (row(y0 + m * xs), row(y0 + m * xe));
        let mut sum = end(je, xe) - end(js, xs);
        if js != je {
            // Into the next row at y = j + 1 going up, y = j going down: the crossing
            // adds P_j - P_(j+1) going up, P_j - P_(j-1) going down, -/+ the difference
            // row j + edge holds.
            let (step, edge) = if je > js { (1, 1) } else { (-1, 0) };
            let inv_m = 1.0 / m;
            let (mut j, mut xa) = (js, xs);
            let mut crossed = Vec4::ZERO;
            while j != je {
                let xb = (((j + edge) as f32 - y0) * inv_m).clamp(xa, xe);
                crossed += lerp((j + edge) as usize, xb);
                (j, xa) = (j + step, xb);
            }
            sum -= crossed * step as f32;
        }
        acc += sum / q.abs();
    }
    [acc.x / acc.w, acc.y / acc.w, acc.z / acc.w]
}

/// The sparse set's part of mip 0 at `r`: each ring cell's radiance times the circle's
/// exact angle inside it over 2 pi, over `runs` of `cells` (the texel's tile's,
/// `plan::charlie::ring_cell_runs`).
#[must_use]
pub fn ring_cells_at(cells: &[RingCell], runs: &[[u32; 2]], r: [f32; 3]) -> [f32; 3] {
    let mut out = [0.0f32; 3];
    for &[lo, hi] in runs {
        for cell in &cells[lo as usize..hi as usize] {
            let m = r[0] * cell.centre[0] + r[1] * cell.centre[1] + r[2] * cell.centre[2];
            if m.abs() > cell.reach_sin {
                continue;
            }
            let w = ring_arc(r, m, cell) / std::f32::consts::TAU;
            for ch in 0..3 {
                out[ch] += w * cell.radiance[ch];
            }
        }
    }
    out
}

/// Mip 0's rest ring (no cells) at the full size of `level` for the texels `list`
/// (indices into a cube of face `level.size`, face-major, row-major): the ridge
/// check's tiles (`plan::charlie::failed_tiles`). Each texel is independent.
#[must_use]
pub fn ring_list(walk: &RingWalk, level: &CharlieLevel, list: &[u32]) -> Vec<[f32; 3]> {
    let size = level.size;
    list.par_iter()
        .map(|&k| {
            let face = CubeFace::ALL[(k / (size * size)) as usize % 6];
            let (i, j) = (k % size, (k / size) % size);
            let d = cube_texel_direction(face, i, j, size).as_vec3().to_array();
            ring_rest(walk, d)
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
    tree: &SparseTree,
    walk: Option<&RingWalk>,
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
    // Mip 0: the rest walked (not for the sparse set's part alone), and the cells each
    // output tile reaches.
    let walk = walk.filter(|_| level.is_ring() && part != CharliePart::Sun);
    let cell_runs = if level.is_ring() && !cells.is_empty() {
        ring_cell_runs(cells, size)
    } else {
        TileRuns::default()
    };
    // Mips >= 1: the lobes' runs of the pyramid, or for the sparse set's part alone the
    // sparse tree's cut for this mip's kernel, per tile (`CharlieLevel::sun_runs`).
    let sun_alone = !level.is_ring() && part == CharliePart::Sun;
    let (runs, from) = if level.is_ring() {
        (TileRuns::default(), pyramid.all())
    } else if sun_alone {
        (level.sun_runs(tree, pyramid.floor_luminance()), &tree.set)
    } else {
        (level.tile_runs(pyramid.sizes()), pyramid.all())
    };

    let (t, per_side) = (TILE.min(size), tiles_per_side(size));
    let direction = |k: u32| {
        let face = CubeFace::ALL[(k / (size * size)) as usize];
        let (i, j) = (k % size, (k / size) % size);
        cube_texel_direction(face, i, j, size).as_vec3().to_array()
    };
    if !level.is_ring() {
        // Per tile, its runs gathered once into one contiguous set, so that every texel
        // of the tile sums full lanes (the runs are short; summed in place, each run's
        // tail cost a third of the time). The same sums in the same order.
        let mut texels = vec![[0.0f32; 3]; (6 * size * size) as usize];
        let tiles: Vec<Vec<(u32, [f32; 3])>> = (0..6 * per_side * per_side)
            .into_par_iter()
            .map(|tile| {
                let set = super::specular::gather(from, runs.of_tile(tile as usize));
                let (f, ti, tj) = (
                    tile / (per_side * per_side),
                    tile % per_side,
                    (tile / per_side) % per_side,
                );
                let mut keys = Vec::with_capacity((t * t) as usize);
                for j in tj * t..(tj * t + t).min(size) {
                    for i in ti * t..(ti * t + t).min(size) {
                        keys.push((f * size + j) * size + i);
                    }
                }
                let dirs: Vec<[f32; 3]> = keys.iter().map(|&k| direction(k)).collect();
                let values = VECTOR_UNIT.dispatch(LobeTile {
                    dirs: &dirs,
                    set: &set,
                    sun,
                    level,
                    sun_alone,
                });
                keys.into_iter().zip(values).collect::<Vec<_>>()
            })
            .collect();
        for (k, v) in tiles.into_iter().flatten() {
            texels[k as usize] = v;
        }
        return Cubemap { size, texels };
    }
    let texels = (0..6 * size * size)
        .into_par_iter()
        .map(|k| {
            let d = direction(k);
            let (f, i, j) = (k / (size * size), k % size, (k / size) % size);
            let tile = ((f * per_side + j / t) * per_side + i / t) as usize;
            let mut v = walk.as_ref().map_or([0.0; 3], |w| ring_rest(w, d));
            if let Some(&[a, b]) = cell_runs.tiles.get(tile) {
                let c = ring_cells_at(cells, &cell_runs.runs[a as usize..b as usize], d);
                for ch in 0..3 {
                    v[ch] += c[ch];
                }
            }
            v
        })
        .collect();
    Cubemap { size, texels }
}

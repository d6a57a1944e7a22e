//! The sparse bright set as a tree, so a tile far from a bright cluster sums the cluster
//! as one term instead of every texel in it (Barnes-Hut). Decided once, here, for every
//! backend: the kernels sum runs of [`SparseTree::set`] as they sum runs of the pyramid.
//!
//! The sparse texels are sorted by cube face and Morton order (at [`FINE`] texels per
//! face side), so every quadtree cell's texels are consecutive; each cell with more than
//! [`LEAF_TEXELS`] texels is split in four. Each cell also has one aggregate term: its
//! radiance x solid angle summed, at the luminance-weighted mean direction. A tile takes
//! the aggregate where the kernel is smooth enough across the cell that the aggregate's
//! error, bounded from the kernel's derivatives ([`aggregate_error`]), is under the
//! plan's tolerance (`FastKnobs::aggregate`) of the cell's own contribution everywhere
//! in the tile, or under [`PEAK_RATIO`] times that of its contribution at the lobe's
//! peak ([`peak_error`]: near the horizon, where the kernel is ~0 and a relative error
//! meaningless; both bounds looked up per lobe in an `ErrorTable` of 4096 distances,
//! each cell holding the larger value at its ends); near the lobe it takes the texels
//! themselves (exactly as before); a
//! cell below the horizon of every texel of the tile is dropped (its kernel weight is
//! exactly 0 there).
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernels"
)]

use crate::math::direction::{direction_to_cube_texel, CubeFace};
use crate::plan::source::SourceSet;
use crate::plan::tiles::{collect_runs, source_index, tile_cone, tiles_per_side, TileRuns};
use crate::texture::equirect::LUMINANCE;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// Cells per cube face side of the finest quadtree level (a cell is ~0.09 deg, finer
/// than the texels of any probe up to 4096 x 2048).
pub const FINE: u32 = 1024;

/// A cell with at most this many texels is a leaf: its texels are summed one by one.
pub const LEAF_TEXELS: usize = 8;

/// The peak tolerance over the tolerance ([`peak_error`] against [`aggregate_error`]).
pub const PEAK_RATIO: f64 = 1e-3;

/// Margin (radians) of the horizon tests: an f32 direction is within ~1e-7 of its f64.
const HORIZON_MARGIN: f64 = 1e-6;

/// One quadtree cell of the sparse set.
#[derive(Clone, Copy, Debug)]
struct Node {
    /// Luminance-weighted mean direction of its texels (unit).
    dir: DVec3,
    /// The largest angle from `dir` to one of its texels (radians).
    radius: f64,
    /// The largest standard deviation of its texels' directions about `dir` (radians).
    spread: f64,
    /// The largest angle from `dir` to one channel's weighted mean direction (radians).
    shift: f64,
    /// Its texels: `set[texels[0]..texels[1]]`.
    texels: [u32; 2],
    /// Its children in `nodes` (empty for a leaf).
    children: [u32; 2],
}

/// The sparse set in tree order with one aggregate term per cell (what the kernels sum)
/// and the quadtree over it.
#[derive(Clone, Debug, Default)]
pub struct SparseTree {
    /// The sparse texels in tree order (face, Morton), then one aggregate per node (at
    /// `texel_count + node index`; its solid angle is the cell's, unused by the kernels,
    /// which add the sparse set to the numerator only).
    pub set: SourceSet,
    /// How many of `set` are texels.
    pub texel_count: usize,
    nodes: Vec<Node>,
    /// The top cells (one per cube face that holds a texel).
    roots: [u32; 2],
}

/// Bound on the relative error of summing a cell as one term at its luminance-weighted
/// mean direction, for the kernel K(d) = max(cos d, 0) / (a2 + c (1 - cos d))^2 of the
/// angle d from R (`alpha`: GGX's alpha, 1 for the clamped cosine), with R between
/// `near` and `far` from every texel of the cell (`far` < pi/2); `spread` is the cell's
/// largest standard deviation of direction about the mean (radians, luminance-weighted),
/// `shift` the largest angle from the mean to one channel's own weighted mean (a colour
/// gradient across the cell).
///
/// The luminance mean cancels the first-order term of the luminance; a channel keeps
/// `shift` |K'| / K (and its own second-order term). The second-order term is at most
/// spread^2 / 2 (|K_rr| + |K_tt|) / K, with K_rr = K'' along the arc to R and K_tt = K' cot d across it (the Laplacian on the
/// sphere). Both are taken at `near` and at `far`, the larger.
#[must_use]
pub fn aggregate_error(spread: f64, shift: f64, near: f64, far: f64, alpha: f64) -> f64 {
    relative_error(spread, shift, alpha, near.max(0.0))
        .max(relative_error(spread, shift, alpha, far))
}

/// [`aggregate_error`] at one distance `d` (< pi/2).
fn relative_error(spread: f64, shift: f64, alpha: f64, d: f64) -> f64 {
    let (first, second) = error_factors(alpha, d);
    shift * first + 0.5 * (spread * spread + shift * shift) * second
}

/// |K'| / K and (|K_rr| + |K_tt|) / K at distance `d` (< pi/2) ([`aggregate_error`]).
fn error_factors(alpha: f64, d: f64) -> (f64, f64) {
    let a2 = alpha * alpha;
    let c = 0.5 * (1.0 - a2);
    let (sin, cos) = d.sin_cos();
    let t = a2 + c * (1.0 - cos);
    // (ln K)' and (ln K)''; K'' / K = l1^2 + l1'; K' cot d / K = l1 cot d.
    let l1 = -sin / cos - 2.0 * c * sin / t;
    let l1p = -1.0 / (cos * cos) - 2.0 * c * (cos * t - c * sin * sin) / (t * t);
    let across = -1.0 - 2.0 * c * cos / t;
    (l1.abs(), (l1 * l1 + l1p).abs() + across.abs())
}

/// The kernel at angle `d` over its peak, K(d) / K(0) (see [`aggregate_error`]).
#[must_use]
pub fn kernel_over_peak(d: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let t = a2 + 0.5 * (1.0 - a2) * (1.0 - d.cos());
    d.cos().max(0.0) * (a2 / t).powi(2)
}

/// Bound on the error of summing a cell as one term, in units of its contribution at
/// the lobe's peak (K(0) times its radiance x solid angle), with R between `near` and
/// `far` from every texel of the cell, `far` possibly past the horizon: the smooth part
/// ([`aggregate_error`] times the kernel, finite up to the horizon), plus, across the
/// horizon, the kink of max(cos d, 0): the texels above it are at most `radius` above,
/// where K'(pi/2) / K(0) = (a2 / (a2 + c))^2.
#[must_use]
pub fn peak_error(spread: f64, shift: f64, radius: f64, near: f64, far: f64, alpha: f64) -> f64 {
    let top = FRAC_PI_2 - HORIZON_MARGIN;
    let at = |d: f64| relative_error(spread, shift, alpha, d) * kernel_over_peak(d, alpha);
    let smooth = at(near.clamp(0.0, top)).max(at(far.min(top)));
    let kink = if far > top {
        kink_slope(alpha) * radius
    } else {
        0.0
    };
    smooth + kink
}

/// K'(pi/2) / K(0) = (a2 / (a2 + c))^2: the slope of max(cos d, 0) at the horizon over
/// the kernel's peak ([`peak_error`]).
fn kink_slope(alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    (a2 / (a2 + 0.5 * (1.0 - a2))).powi(2)
}

/// [`relative_error`]'s two factors, alone and times [`kernel_over_peak`], for one lobe
/// on a grid of distances from 0 to the horizon, each cell holding the larger value at its two ends
/// (the functions are smooth on the scale of the lobe, the cells 1/4096 of pi/2): what
/// a tile's cut looks up per cell of the tree instead of evaluating them.
struct ErrorTable {
    /// |K'| / K, per cell.
    first: Vec<f64>,
    /// (|K_rr| + |K_tt|) / K, per cell.
    second: Vec<f64>,
    /// The same two times K / K(0) (finite up to the horizon, where |K'| / K is not).
    first_peak: Vec<f64>,
    second_peak: Vec<f64>,
    /// Cells per radian.
    scale: f64,
    /// The kink of max(cos d, 0) at the horizon, K'(pi/2) / K(0).
    kink: f64,
}

impl ErrorTable {
    const CELLS: usize = 4096;

    fn new(alpha: f64) -> Self {
        let top = FRAC_PI_2 - HORIZON_MARGIN;
        let step = top / Self::CELLS as f64;
        let ends: Vec<[f64; 4]> = (0..=Self::CELLS)
            .map(|j| {
                let d = (j as f64 * step).min(top);
                let (first, second) = error_factors(alpha, d);
                let k = kernel_over_peak(d, alpha);
                [first, second, first * k, second * k]
            })
            .collect();
        let cell =
            |i: usize| -> Vec<f64> { ends.windows(2).map(|w| w[0][i].max(w[1][i])).collect() };
        ErrorTable {
            first: cell(0),
            second: cell(1),
            first_peak: cell(2),
            second_peak: cell(3),
            scale: 1.0 / step,
            kink: kink_slope(alpha),
        }
    }

    /// Whether a tile whose (R, l) pairs with the cell `nd` are between `near` and `far`
    /// apart sums its aggregate: [`aggregate_error`] within `tolerance` where the cell is
    /// above the horizon of the whole tile, or [`peak_error`] within `PEAK_RATIO
    /// tolerance`, both bounded from the table.
    fn takes_aggregate(&self, nd: &Node, near: f64, far: f64, tolerance: f64) -> bool {
        let top = FRAC_PI_2 - HORIZON_MARGIN;
        let at = |d: f64| ((d.clamp(0.0, top) * self.scale) as usize).min(Self::CELLS - 1);
        let (jn, jf) = (at(near), at(far));
        // The second-order factor takes the shift's square too (relative_error).
        let q = 0.5 * (nd.spread * nd.spread + nd.shift * nd.shift);
        let rel = |j: usize| nd.shift * self.first[j] + q * self.second[j];
        let (rn, rf) = (rel(jn), rel(jf));
        if far <= top && rn.max(rf) <= tolerance {
            return true;
        }
        let kink = if far > top {
            self.kink * nd.radius
        } else {
            0.0
        };
        let peak = |j: usize| nd.shift * self.first_peak[j] + q * self.second_peak[j];
        peak(jn).max(peak(jf)) + kink <= PEAK_RATIO * tolerance
    }
}

impl SparseTree {
    /// The tree of the sparse set `sun` (any order).
    #[must_use]
    pub fn new(sun: &SourceSet) -> Self {
        let n = sun.len();
        let dir = |k: usize| {
            DVec3::new(
                f64::from(sun.dir[0][k]),
                f64::from(sun.dir[1][k]),
                f64::from(sun.dir[2][k]),
            )
        };
        let key = |k: usize| {
            let (face, i, j) = direction_to_cube_texel(dir(k), FINE);
            source_index(face.index(), i, j, FINE) as u64
        };
        // Tree order; ties (two texels in one fine cell) by the given order.
        let mut order: Vec<(u64, usize)> = (0..n).map(|k| (key(k), k)).collect();
        order.sort_unstable();
        let mut set = SourceSet::default();
        for &(_, k) in &order {
            for c in 0..3 {
                set.dir[c].push(sun.dir[c][k]);
                set.weighted[c].push(sun.weighted[c][k]);
            }
            set.omega.push(sun.omega[k]);
        }
        let keys: Vec<u64> = order.iter().map(|&(key, _)| key).collect();
        let texel = |k: usize| dir(order[k].1);
        // A cell is a Morton range [start, start + span) of fine-cell keys.
        let span_face = u64::from(FINE) * u64::from(FINE);
        let range = |start: u64, span: u64| {
            let lo = keys.partition_point(|&k| k < start);
            let hi = keys.partition_point(|&k| k < start + span);
            [lo as u32, hi as u32]
        };
        let mut nodes: Vec<Node> = Vec::new();
        let mut cells: Vec<(u64, u64)> = Vec::new();
        for face in CubeFace::ALL {
            let start = face.index() as u64 * span_face;
            let texels = range(start, span_face);
            if texels[1] > texels[0] {
                nodes.push(node(&set, texels, &texel));
                cells.push((start, span_face));
            }
        }
        let roots = [0, nodes.len() as u32];
        let mut i = 0;
        while i < nodes.len() {
            let [lo, hi] = nodes[i].texels;
            let (mut start, mut span) = cells[i];
            while (hi - lo) as usize > LEAF_TEXELS && span >= 4 {
                let children: Vec<((u64, u64), [u32; 2])> = (0..4)
                    .map(|c| (start + c * span / 4, span / 4))
                    .map(|child| (child, range(child.0, child.1)))
                    .filter(|(_, t)| t[1] > t[0])
                    .collect();
                // A cell whose texels all lie in one quarter is that quarter (the same
                // texels, so the same node): no chain of one-child cells to walk.
                if let [(child, _)] = children[..] {
                    (start, span) = child;
                    continue;
                }
                let first = nodes.len() as u32;
                for (child, texels) in children {
                    nodes.push(node(&set, texels, &texel));
                    cells.push(child);
                }
                nodes[i].children = [first, nodes.len() as u32];
                break;
            }
            i += 1;
        }
        // The aggregates, after the texels, in node order.
        for nd in &nodes {
            let [lo, hi] = nd.texels;
            let (lo, hi) = (lo as usize, hi as usize);
            let sum = |v: &Vec<f32>| v[lo..hi].iter().map(|&x| f64::from(x)).sum::<f64>();
            let weighted = [
                sum(&set.weighted[0]),
                sum(&set.weighted[1]),
                sum(&set.weighted[2]),
            ];
            let omega = sum(&set.omega);
            for c in 0..3 {
                set.dir[c].push(nd.dir[c] as f32);
                set.weighted[c].push(weighted[c] as f32);
            }
            set.omega.push(omega as f32);
        }
        SparseTree {
            set,
            texel_count: n,
            nodes,
            roots,
        }
    }

    /// Every output tile's runs of [`SparseTree::set`] for a cube of face `size` and a
    /// GGX lobe of `alpha` (1: the irradiance's clamped cosine, as broad): per tile, the
    /// quadtree cut of [`aggregate_error`] and [`peak_error`] at `tolerance` (see the
    /// module; 0: every texel one by one).
    #[must_use]
    pub fn tile_runs(&self, size: u32, alpha: f64, tolerance: f64) -> TileRuns {
        let per_side = tiles_per_side(size);
        let agg = self.texel_count as u32;
        let table = ErrorTable::new(alpha);
        let per_tile: Vec<Vec<[u32; 2]>> = (0..6 * per_side * per_side)
            .into_par_iter()
            .map(|k| {
                let (_, centre, tile_radius) = tile_cone(k, size);
                let mut runs: Vec<[u32; 2]> = Vec::new();
                let mut push = |lo: u32, hi: u32| match runs.last_mut() {
                    Some(r) if r[1] == lo => r[1] = hi,
                    _ => runs.push([lo, hi]),
                };
                let mut stack: Vec<u32> = (self.roots[0]..self.roots[1]).rev().collect();
                while let Some(i) = stack.pop() {
                    let nd = &self.nodes[i as usize];
                    let d = angle(centre, nd.dir);
                    // Every (R, l) pair of the tile and the cell: nearest and farthest.
                    let near = d - tile_radius - nd.radius;
                    let far = d + tile_radius + nd.radius;
                    if near >= FRAC_PI_2 + HORIZON_MARGIN {
                        continue;
                    }
                    // Within the tolerance of its own contribution everywhere in the tile,
                    // or far below its contribution at the lobe's peak.
                    let smooth = tolerance > 0.0 && table.takes_aggregate(nd, near, far, tolerance);
                    let [c0, c1] = nd.children;
                    if smooth {
                        push(agg + i, agg + i + 1);
                    } else if c1 == c0 {
                        push(nd.texels[0], nd.texels[1]);
                    } else {
                        stack.extend((c0..c1).rev());
                    }
                }
                runs
            })
            .collect();
        collect_runs(per_tile)
    }
}

/// The angle between unit vectors (radians).
fn angle(a: DVec3, b: DVec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos()
}

/// A cell over `set.texels[lo..hi]` (`texel(k)`: the k-th texel's direction in f64):
/// its luminance-weighted mean direction, radius, spread and colour shift.
fn node(set: &SourceSet, [lo, hi]: [u32; 2], texel: &dyn Fn(usize) -> DVec3) -> Node {
    let (lo, hi) = (lo as usize, hi as usize);
    let channel = |c: usize, k: usize| f64::from(set.weighted[c][k]);
    let lum = |k: usize| (0..3).map(|c| LUMINANCE[c] * channel(c, k)).sum::<f64>();
    let mean = |w: &dyn Fn(usize) -> f64| -> DVec3 { (lo..hi).map(|k| w(k) * texel(k)).sum() };
    let dir = mean(&lum).try_normalize().unwrap_or_else(|| texel(lo));
    let radius = (lo..hi).map(|k| angle(dir, texel(k))).fold(0.0, f64::max);
    // The weighted covariance of the offsets in the tangent plane at `dir`; its larger
    // eigenvalue is the spread's square.
    let (e1, e2) = dir.any_orthonormal_pair();
    let (mut sxx, mut sxy, mut syy, mut total) = (0.0, 0.0, 0.0, 0.0);
    for k in lo..hi {
        let (l, w) = (texel(k), lum(k));
        let (x, y) = (l.dot(e1), l.dot(e2));
        sxx += w * x * x;
        sxy += w * x * y;
        syy += w * y * y;
        total += w;
    }
    let spread = if total > 0.0 {
        let (a, b, c) = (sxx / total, sxy / total, syy / total);
        (0.5 * (a + c) + (0.25 * (a - c).powi(2) + b * b).sqrt()).sqrt()
    } else {
        radius
    };
    let shift = (0..3)
        .filter_map(|c| mean(&|k| channel(c, k)).try_normalize())
        .map(|m| angle(dir, m))
        .fold(0.0, f64::max);
    Node {
        dir,
        radius,
        spread,
        shift,
        texels: [lo as u32, hi as u32],
        children: [0, 0],
    }
}

#[cfg(test)]
mod tests;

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
/// `shift` |K'| / K (and its own second-order term). The second-order term is at most spread^2 / 2 (|K_rr| + |K_tt|) / K,
/// with K_rr = K'' along the arc to R and K_tt = K' cot d across it (the Laplacian on the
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
    let (dn, df) = (near.clamp(0.0, top), far.min(top));
    let (rn, rf) = (
        relative_error(spread, shift, alpha, dn),
        relative_error(spread, shift, alpha, df),
    );
    peak_from(rn, rf, dn, df, radius, far, alpha)
}

/// [`peak_error`] from the relative errors `rn`, `rf` at `dn`, `df` (the distances
/// clamped below the horizon).
fn peak_from(rn: f64, rf: f64, dn: f64, df: f64, radius: f64, far: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let smooth = (rn * kernel_over_peak(dn, alpha)).max(rf * kernel_over_peak(df, alpha));
    let kink = if far > FRAC_PI_2 - HORIZON_MARGIN {
        (a2 / (a2 + 0.5 * (1.0 - a2))).powi(2) * radius
    } else {
        0.0
    };
    smooth + kink
}

/// [`relative_error`]'s two factors, alone and times [`kernel_over_peak`], for one lobe on a grid of
/// distances from 0 to the horizon, each cell holding the larger value at its two ends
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
        let a2 = alpha * alpha;
        ErrorTable {
            first: cell(0),
            second: cell(1),
            first_peak: cell(2),
            second_peak: cell(3),
            scale: 1.0 / step,
            kink: (a2 / (a2 + 0.5 * (1.0 - a2))).powi(2),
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
mod tests {
    use super::*;
    use crate::plan::tiles::TILE;

    /// The contract's kernel up to a constant (`backend::cpu::specular`).
    fn kernel(alpha: f64, mu: f64) -> f64 {
        let a2 = alpha * alpha;
        let t = a2 + 0.5 * (1.0 - a2) * (1.0 - mu);
        mu.max(0.0) / (t * t)
    }

    #[test]
    fn the_error_bound_holds_for_the_kernel() {
        let mut checked = 0;
        for alpha in [0.02, 0.0625, 0.25, 0.5625, 1.0] {
            for d in (0..=28).map(|k| f64::from(k) * 0.05) {
                for spread in [1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1] {
                    let (near, far) = (d - spread, d + spread);
                    if far >= FRAC_PI_2 {
                        continue;
                    }
                    let at = |a: f64| kernel(alpha, a.cos());
                    // Two equal texels at +-spread from the mean: along the arc to R, and
                    // across it (at angle acos(cos d cos spread) from R).
                    let along = 0.5 * (at(d + spread) + at((d - spread).abs()));
                    let across = at((d.cos() * spread.cos()).acos());
                    let bound = aggregate_error(spread, 0.0, near, far, alpha);
                    if bound > 0.05 {
                        continue;
                    }
                    for exact in [along, across] {
                        let err = (exact / at(d) - 1.0).abs();
                        assert!(
                            err <= bound,
                            "alpha {alpha}, spread {spread}, d {d}: {err} > {bound}"
                        );
                    }
                    // A channel all at one texel `spread` nearer R than the luminance mean.
                    let err = (at((d - spread).abs()) / at(d) - 1.0).abs();
                    let bound = aggregate_error(0.0, spread, near, far, alpha);
                    if bound <= 0.05 {
                        assert!(
                            err <= bound,
                            "shift: alpha {alpha}, {spread}, d {d}: {err} > {bound}"
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 300, "{checked}");
    }

    /// A sparse set of three bright blobs (one with a colour gradient across it, one
    /// straddling a cube edge) and scattered texels, as `split_sun` would give it.
    fn blobs() -> SourceSet {
        let mut set = SourceSet::default();
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let centres = [
            (DVec3::new(0.3, 0.9, -0.2), 0.08, 900),
            (DVec3::new(1.0, 0.02, 0.99), 0.03, 400),
            (DVec3::new(-0.5, -0.2, 0.8), 0.15, 600),
        ];
        for (b, &(c, size, count)) in centres.iter().enumerate() {
            let c = c.normalize();
            let (e1, e2) = c.any_orthonormal_pair();
            for _ in 0..count {
                let (u, v) = (next() - 0.5, next() - 0.5);
                let d = (c + size * (u * e1 + v * e2)).normalize();
                let red = if b == 0 { 1.0 + 4.0 * u } else { 1.0 };
                set.push(d, [1e4 * red, 1e4, 1e4 * (1.0 + next())], 1e-5);
            }
        }
        for _ in 0..200 {
            let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            set.push(d, [3e3, 2e3, 1e3], 2e-5);
        }
        set
    }

    /// Every texel of the set is summed once per tile (itself or one cell holding it)
    /// unless it is below the horizon of the whole tile; and the cut's sum is within the
    /// tolerance of the exact sum of every texel: at most `tolerance` of it plus
    /// `PEAK_RATIO tolerance` of the set's contribution at the lobe's peak.
    #[test]
    fn tile_runs_sum_every_texel_once_within_the_tolerance() {
        use crate::math::direction::cube_texel_direction;
        let sun = blobs();
        let tree = SparseTree::new(&sun);
        let n = tree.texel_count;
        assert_eq!(n, sun.len());
        let dir = |k: usize| {
            DVec3::new(
                f64::from(tree.set.dir[0][k]),
                f64::from(tree.set.dir[1][k]),
                f64::from(tree.set.dir[2][k]),
            )
        };
        let total: [f64; 3] = std::array::from_fn(|c| {
            tree.set.weighted[c][..n]
                .iter()
                .map(|&v| f64::from(v))
                .sum()
        });
        let mut aggregated = 0usize;
        for (alpha, size, tolerance) in [(0.0625, 64, 1e-3), (0.25, 32, 4e-3), (1.0, 16, 1e-3)] {
            let runs = tree.tile_runs(size, alpha, tolerance);
            let kernel = |r: DVec3, l: DVec3| {
                let a2 = alpha * alpha;
                let mu = r.dot(l);
                let t = a2 + 0.5 * (1.0 - a2) * (1.0 - mu);
                mu.max(0.0) / (t * t)
            };
            let peak = 1.0 / (alpha * alpha * alpha * alpha);
            let (per_side, t) = (tiles_per_side(size), TILE.min(size));
            for (tile, &[a, b]) in runs.tiles.iter().enumerate() {
                let tile = tile as u32;
                let face = CubeFace::ALL[(tile / (per_side * per_side)) as usize];
                let (ti, tj) = (tile % per_side, (tile / per_side) % per_side);
                // Each texel: how many terms hold it.
                let mut held = vec![0u32; n];
                for &[lo, hi] in &runs.runs[a as usize..b as usize] {
                    for k in lo..hi {
                        let k = k as usize;
                        if k < n {
                            held[k] += 1;
                        } else {
                            aggregated += 1;
                            let [l0, l1] = tree.nodes[k - n].texels;
                            for h in &mut held[l0 as usize..l1 as usize] {
                                *h += 1;
                            }
                        }
                    }
                }
                let texels: Vec<DVec3> = (0..t * t)
                    .map(|e| cube_texel_direction(face, ti * t + e % t, tj * t + e / t, size))
                    .collect();
                for (k, &h) in held.iter().enumerate() {
                    let above = texels.iter().any(|r| r.dot(dir(k)) > 0.0);
                    assert!(h == 1 || (h == 0 && !above), "texel {k} held {h} times");
                }
                for r in texels {
                    for c in 0..3 {
                        let exact: f64 = (0..n)
                            .map(|k| kernel(r, dir(k)) * f64::from(tree.set.weighted[c][k]))
                            .sum();
                        let cut: f64 = runs.runs[a as usize..b as usize]
                            .iter()
                            .flat_map(|&[lo, hi]| lo as usize..hi as usize)
                            .map(|k| kernel(r, dir(k)) * f64::from(tree.set.weighted[c][k]))
                            .sum();
                        let bar = tolerance * exact + PEAK_RATIO * tolerance * peak * total[c];
                        assert!(
                            (cut - exact).abs() <= bar,
                            "alpha {alpha}: {cut} vs {exact} (bar {bar})"
                        );
                    }
                }
            }
        }
        assert!(aggregated > 1000, "the cut aggregates ({aggregated} terms)");
    }

    /// The table's decision never takes an aggregate the exact bounds would refuse (up
    /// to the cells' resolution: 1 % of slack on the bound).
    #[test]
    fn the_table_is_as_strict_as_the_bounds() {
        let mut taken = 0;
        for alpha in [0.0625, 0.25, 0.5625, 1.0] {
            let table = ErrorTable::new(alpha);
            for k in 0..4000u32 {
                let f = |m: u32, n: u32| f64::from((k * m + n) % 1000) / 1000.0;
                let nd = Node {
                    dir: DVec3::Z,
                    radius: 0.05 * f(7, 3),
                    spread: 0.02 * f(13, 5),
                    shift: 0.002 * f(17, 11),
                    texels: [0, 0],
                    children: [0, 0],
                };
                // A tile's centre at d from the cell's mean, the tile's radius plus the
                // cell's r: the pairs are between d - r and d + r apart.
                let (d, r) = (1.6 * f(31, 7), nd.radius + 0.1 * f(37, 1));
                let (near, far) = (d - r, d + r);
                let tolerance = [1e-4, 1e-3, 4e-3][(k % 3) as usize];
                if !table.takes_aggregate(&nd, near, far, tolerance) {
                    continue;
                }
                taken += 1;
                let smooth = far <= FRAC_PI_2 - HORIZON_MARGIN
                    && aggregate_error(nd.spread, nd.shift, near, far, alpha) <= 1.01 * tolerance;
                let peak = peak_error(nd.spread, nd.shift, nd.radius, near, far, alpha)
                    <= 1.01 * PEAK_RATIO * tolerance;
                assert!(
                    smooth || peak,
                    "alpha {alpha}, {nd:?}, near {near}, far {far}"
                );
            }
        }
        assert!(taken > 500, "{taken}");
    }
}

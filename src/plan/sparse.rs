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
pub use crate::plan::bound::{aggregate_error, kernel_over_peak, peak_error, Lobe};
use crate::plan::bound::{ErrorTable, HORIZON_MARGIN};
use crate::plan::source::SourceSet;
use crate::plan::tiles::{
    collect_runs, push_run, source_index, tile_cone, tiles_per_side, TileRuns,
};
use crate::texture::equirect::LUMINANCE;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// Cells per cube face side of the finest quadtree level (a cell is ~0.09 deg, finer
/// than the texels of any probe up to 4096 x 2048).
pub const FINE: u32 = 1024;

/// A cell with at most this many texels is a leaf: its texels are summed one by one.
pub const LEAF_TEXELS: usize = 8;

pub use crate::plan::bound::PEAK_RATIO;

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
    /// The luminance-weighted mean squared chord distance of its texels' directions
    /// from `dir`, their own spreads included (`SourceSet::spread`): the aggregate's
    /// spread, for the horizon's kink.
    m2: f64,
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
            if let Some(&m2) = sun.spread.get(k) {
                set.spread.push(m2);
            }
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
            if !sun.spread.is_empty() {
                set.spread.push(nd.m2 as f32);
            }
        }
        SparseTree {
            set,
            texel_count: n,
            nodes,
            roots,
        }
    }

    /// Every output tile's runs of [`SparseTree::set`] for a cube of face `size` and the
    /// kernel `lobe` (a GGX lobe, `Lobe::Ggx(1.0)` the irradiance's clamped cosine, or a
    /// Charlie mip's): per tile, the
    /// quadtree cut of [`aggregate_error`] and [`peak_error`] at `tolerance` (see the
    /// module; 0: every texel one by one). `floor` is the least luminance an output
    /// texel is taken to have (`SourcePyramid::floor_luminance`): near the horizon a
    /// cell is held to `tolerance` of it, where that is stricter than [`PEAK_RATIO`] of
    /// its own peak (a bright strip at the horizon of sky texels: 1.8 % off).
    #[must_use]
    pub fn tile_runs(&self, size: u32, lobe: Lobe, tolerance: f64, floor: f64) -> TileRuns {
        let per_side = tiles_per_side(size);
        let agg = self.texel_count as u32;
        let table = ErrorTable::new(lobe);
        // A cell's contribution at the lobe's peak, in output units per unit of its
        // luminance x solid angle: the kernel's peak over its integral (the sparse set is
        // added to the numerator normalised by it).
        let peak_gain = lobe.peak_gain();
        let lum = |g: usize| -> f64 {
            (0..3)
                .map(|c| LUMINANCE[c] * f64::from(self.set.weighted[c][g]))
                .sum()
        };
        let per_tile: Vec<Vec<[u32; 2]>> = (0..6 * per_side * per_side)
            .into_par_iter()
            .map(|k| {
                let (_, centre, tile_radius) = tile_cone(k, size);
                let mut runs: Vec<[u32; 2]> = Vec::new();
                let mut push = |lo: u32, hi: u32| push_run(&mut runs, lo, hi);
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
                    let cell = crate::plan::bound::Cell {
                        spread: nd.spread,
                        shift: nd.shift,
                        radius: nd.radius,
                    };
                    let peak = lum((agg + i) as usize) * peak_gain;
                    let ratio = if peak > 0.0 {
                        floor / peak
                    } else {
                        f64::INFINITY
                    };
                    let smooth =
                        tolerance > 0.0 && table.takes_aggregate(cell, near, far, tolerance, ratio);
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
    let mut m2 = 0.0;
    for k in lo..hi {
        let (l, w) = (texel(k), lum(k));
        let (x, y) = (l.dot(e1), l.dot(e2));
        sxx += w * x * x;
        sxy += w * x * y;
        syy += w * y * y;
        total += w;
        let own = set.spread.get(k).map_or(0.0, |&v| f64::from(v));
        m2 += w * ((l - dir).length_squared() + own);
    }
    let m2 = if total > 0.0 { m2 / total } else { 0.0 };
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
        m2,
        texels: [lo as u32, hi as u32],
        children: [0, 0],
    }
}

#[cfg(test)]
mod tests;

//! Output tiles and the quadtree cuts over them: per tile of an output cube, the runs of
//! source texels its kernels sum (the pyramid's cut in `plan::fast`, the sparse tree's
//! in `plan::sparse`, the Charlie kernel's in `plan::charlie`). Decided once, here, for
//! every backend.

use crate::math::direction::{cube_texel_direction, CubeFace};
use glam::DVec3;
use rayon::prelude::*;

/// Output tiles are `TILE` x `TILE` texels (a whole face when smaller): one GPU workgroup,
/// one CPU task, one near/far split.
pub const TILE: u32 = 8;

/// Index of texel (`face`, `i`, `j`) in a source level of face size `n`: face-major, Morton
/// (Z) order within a face, so the `f` x `f` children of a coarser texel are the `f * f`
/// consecutive entries from `f * f *` (its own in-face index).
#[must_use]
pub fn source_index(face: usize, i: u32, j: u32, n: u32) -> usize {
    let spread = |v: u32| {
        let mut x = u64::from(v) & 0xffff;
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    face * (n as usize) * (n as usize) + (spread(i) | (spread(j) << 1)) as usize
}

/// Number of output tiles per face side of a level of face size `size`.
#[must_use]
pub fn tiles_per_side(size: u32) -> u32 {
    size.div_ceil(TILE.min(size))
}

/// Every output tile's runs of source texels: tile `k` (face, row, column order) sums
/// `runs[tiles[k][0]..tiles[k][1]]`, each run `[start, end)` into the pyramid's
/// concatenated texels (levels largest first, each in [`source_index`] order, at
/// [`level_offsets`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TileRuns {
    /// Per tile, its range of `runs`.
    pub tiles: Vec<[u32; 2]>,
    /// Runs of concatenated source texels.
    pub runs: Vec<[u32; 2]>,
}

impl TileRuns {
    /// Tile `k`'s runs.
    #[must_use]
    pub fn of_tile(&self, k: usize) -> &[[u32; 2]] {
        let [a, b] = self.tiles[k];
        &self.runs[a as usize..b as usize]
    }
}

/// Offsets of the levels of face sizes `sizes` (largest first) in the concatenated
/// texels, and the total as a last entry.
#[must_use]
pub fn level_offsets(sizes: &[u32]) -> Vec<u32> {
    let mut out = vec![0u32];
    for &n in sizes {
        out.push(out[out.len() - 1] + 6 * n * n);
    }
    out
}

/// Index into `sizes` (largest first, halving, down to 8) of face size `n` (clamped to
/// the sizes held).
#[must_use]
pub fn size_index(sizes: &[u32], n: u32) -> usize {
    let top = sizes[0];
    ((top / n.clamp(8.min(top), top)).trailing_zeros() as usize).min(sizes.len() - 1)
}

/// Tile `k` (face, row, column order) of a cube of face `size`: its face, the unit
/// direction of its centre and its angular radius (radians, the largest angle from the
/// centre to a corner).
#[must_use]
pub fn tile_cone(k: u32, size: u32) -> (CubeFace, DVec3, f64) {
    let per_side = tiles_per_side(size);
    let t = TILE.min(size);
    let n = f64::from(size);
    let coord = |k: u32| 2.0 * f64::from(k.min(size)) / n - 1.0;
    let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
    let (ti, tj) = (k % per_side, (k / per_side) % per_side);
    let (a0, a1) = (coord(ti * t), coord(ti * t + t));
    let (b0, b1) = (coord(tj * t), coord(tj * t + t));
    let centre = face.direction(0.5 * (a0 + a1), 0.5 * (b0 + b1)).normalize();
    let radius = [(a0, b0), (a1, b0), (a0, b1), (a1, b1)]
        .iter()
        .map(|&(a, b)| {
            centre
                .dot(face.direction(a, b).normalize())
                .clamp(-1.0, 1.0)
                .acos()
        })
        .fold(0.0, f64::max);
    (face, centre, radius)
}

/// Appends the run `[lo, hi)` to `runs`, extending the last run where it ends at `lo`.
pub fn push_run(runs: &mut Vec<[u32; 2]>, lo: u32, hi: u32) {
    match runs.last_mut() {
        Some(r) if r[1] == lo => r[1] = hi,
        _ => runs.push([lo, hi]),
    }
}

/// Assembles per-tile runs (tile order) into [`TileRuns`].
#[must_use]
pub fn collect_runs(per_tile: Vec<Vec<[u32; 2]>>) -> TileRuns {
    let mut out = TileRuns::default();
    for r in per_tile {
        let s = out.runs.len() as u32;
        out.runs.extend(r);
        out.tiles.push([s, out.runs.len() as u32]);
    }
    out
}

/// What a quadtree cut does with one source texel ([`quadtree_runs`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cut {
    /// Replace it by its four children (one level finer).
    Refine,
    /// Sum it.
    Keep,
    /// Leave it out (its kernel weight is 0 for every texel of the tile).
    Drop,
}

/// Every output tile's runs by a quadtree cut of the pyramid of face sizes `sizes`
/// (largest first, halving; the coarsest is 8), decided per tile by texel centres, so
/// the kept texels tile the sphere (less the dropped ones) for every texel of the tile.
/// From the coarsest level down, `decide(tile radius)` gives the tile's rule, called
/// with (level index, cos of the angle from the tile's centre to the texel's centre);
/// level `finest` is never refined.
pub fn quadtree_runs<R, D>(size: u32, sizes: &[u32], finest: usize, decide: D) -> TileRuns
where
    R: Fn(usize, f64) -> Cut,
    D: Fn(f64) -> R + Sync,
{
    let kc = sizes.len() - 1;
    let offsets = level_offsets(sizes);
    // Texel centres of the levels from the finest one to the coarsest, in index order.
    let dirs: Vec<Vec<glam::DVec3>> = (0..=kc)
        .map(|k| {
            if k < finest {
                return Vec::new();
            }
            let n = sizes[k];
            let mut d = vec![glam::DVec3::ZERO; 6 * (n * n) as usize];
            for f in CubeFace::ALL {
                for j in 0..n {
                    for i in 0..n {
                        d[source_index(f.index(), i, j, n)] = cube_texel_direction(f, i, j, n);
                    }
                }
            }
            d
        })
        .collect();
    let per_side = tiles_per_side(size);
    let per_tile: Vec<Vec<[u32; 2]>> = (0..6 * per_side * per_side)
        .into_par_iter()
        .map(|k| {
            let (_, centre, radius) = tile_cone(k, size);
            let rule = decide(radius);
            let mut runs: Vec<[u32; 2]> = Vec::new();
            let mut stack: Vec<(usize, u32)> = (0..6 * sizes[kc] * sizes[kc])
                .rev()
                .map(|i| (kc, i))
                .collect();
            while let Some((l, i)) = stack.pop() {
                let cos_d = centre.dot(dirs[l][i as usize]);
                match rule(l, cos_d) {
                    Cut::Refine if l > finest => {
                        stack.extend((0..4).rev().map(|c| (l - 1, 4 * i + c)));
                        continue;
                    }
                    Cut::Drop => continue,
                    _ => {}
                }
                let g = offsets[l] + i;
                push_run(&mut runs, g, g + 1);
            }
            runs
        })
        .collect();
    collect_runs(per_tile)
}

//! Mip 0's ring ([`super`]'s module doc): the sparse set's texels as the circle meets
//! them ([`RingCell`], listed per output tile by [`ring_cell_runs`]), and the rest as the
//! walk reads it ([`ring_rest`], built once per mip as [`RingWalk`]).

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::fast::TileRuns;
use crate::texture::Cubemap;
use std::f64::consts::FRAC_PI_2;

/// One texel of the chain's level 0 that holds part of the sparse bright set, as mip 0's
/// ring sees it: the texel is the intersection of four half-spaces through the origin
/// (its edges are great-circle arcs), so the circle meets it in one arc, the overlap of
/// four half circles. f32: the kernels' inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingCell {
    /// The texel centre's direction.
    pub centre: [f32; 3],
    /// sin of the texel's angular radius (its farthest corner from the centre, widened
    /// by 0.1 %): a circle perpendicular to R with |R . centre| above it misses the texel.
    pub reach_sin: f32,
    /// The four half-spaces' normals p (p . d >= 0 inside): a >= a0, a <= a1, b >= b0,
    /// b <= b1 in the face coordinates of `math::direction::CubeFace::direction`.
    pub planes: [[f32; 3]; 4],
    /// The sparse set's part of the texel's radiance (RGB): level 0 minus the rest.
    pub radiance: [f32; 3],
}

/// The ring cells of level 0 `top` (the whole probe) against `rest` (the same texels
/// without the sparse set): every texel where they differ, face-major, row-major.
#[must_use]
pub fn ring_cells(top: &Cubemap, rest: &Cubemap) -> Vec<RingCell> {
    let n = top.size;
    let mut cells = Vec::new();
    for face in CubeFace::ALL {
        let o = face.direction(0.0, 0.0);
        let (u, v) = (face.direction(1.0, 0.0) - o, face.direction(0.0, 1.0) - o);
        for j in 0..n {
            for i in 0..n {
                let (t, r) = (top.get(face, i, j), rest.get(face, i, j));
                if t == r {
                    continue;
                }
                let edge = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
                let (a0, a1, b0, b1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                let c = cube_texel_direction(face, i, j, n);
                let reach = [(a0, b0), (a1, b0), (a0, b1), (a1, b1)]
                    .iter()
                    .map(|&(a, b)| {
                        c.dot(face.direction(a, b).normalize())
                            .clamp(-1.0, 1.0)
                            .acos()
                    })
                    .fold(0.0, f64::max)
                    * 1.001;
                let planes = [u - a0 * o, a1 * o - u, v - b0 * o, b1 * o - v]
                    .map(|p| p.normalize().as_vec3().to_array());
                cells.push(RingCell {
                    centre: c.as_vec3().to_array(),
                    reach_sin: reach.sin() as f32,
                    planes,
                    radiance: [0, 1, 2].map(|ch| (t[ch] - r[ch]).max(0.0)),
                });
            }
        }
    }
    cells
}

/// The rest as mip 0's walk reads it ([`super`]'s module doc): per texel of `rest`, its radiance
/// times w and w, w = 1 / (1 + a^2 + b^2) at the texel centre (the circle's angle per
/// unit of line length, up to each face's constant). Row j's prefix sums P_j(0) = 0,
/// P_j(i + 1) = P_j(i) + T_j(i), linearly interpolated, are the exact antiderivative of the
/// row's piecewise-constant texels, so the line's integral over x0..x1 of row j is
/// P_j(x1) - P_j(x0). Summed over the rows a line crosses, the two ends of each crossing
/// telescope into one term, Q_k = P_k - P_(k-1) at the crossing of rows k - 1 and k (one
/// read where the rows' two reads were): the walk reads Q at each crossing and P only at
/// its two ends, which lie on a face's edge (x = 0, where P = 0; x = n, the row's total;
/// or in row 0 or n - 1, where the line enters or leaves through the bottom or top).
///
/// Per face n + 2 rows of n + 1 ([`ring_block`]; f64 sums, stored f32): rows 0..n are Q_j
/// (Q_0 = P_0), row n is P_(n-1), row n + 1 the rows' totals P_j(n) (n, then a zero). The
/// six faces face-major, then the six again transposed (rows along b), so that a walk
/// along either axis reads rows.
#[must_use]
pub fn ring_rest(rest: &Cubemap) -> Vec<[f32; 4]> {
    let n = rest.size as usize;
    let coord = |k: usize| 2.0 * (k as f64 + 0.5) / n as f64 - 1.0;
    let texel = |f: usize, i: usize, j: usize| -> [f64; 4] {
        let t = rest.texels[(f * n + j) * n + i].map(f64::from);
        let (a, b) = (coord(i), coord(j));
        let w = 1.0 / (1.0 + a * a + b * b);
        [t[0] * w, t[1] * w, t[2] * w, w]
    };
    let f32s = |v: [f64; 4]| v.map(|x| x as f32);
    let mut out = Vec::with_capacity(12 * ring_block(n));
    // Row k of face f: along a (texel (x, k)), then in the copy along b (texel (k, x)).
    for (f, along_b) in (0..6).map(|f| (f, false)).chain((0..6).map(|f| (f, true))) {
        let mut below = vec![[0.0f64; 4]; n + 1];
        let mut totals = Vec::with_capacity(n + 1);
        for k in 0..n {
            let mut row = vec![[0.0f64; 4]; n + 1];
            for x in 0..n {
                let t = if along_b {
                    texel(f, k, x)
                } else {
                    texel(f, x, k)
                };
                row[x + 1] = std::array::from_fn(|c| row[x][c] + t[c]);
            }
            out.extend(
                row.iter()
                    .zip(&below)
                    .map(|(p, b)| f32s(std::array::from_fn(|c| p[c] - b[c]))),
            );
            totals.push(f32s(row[n]));
            below = row;
        }
        out.extend(below.iter().map(|p| f32s(*p)));
        totals.push([0.0; 4]);
        out.extend(totals);
    }
    out
}

/// Mip 0's rest as its walk reads it, built once per mip and read by every pass of it and
/// by both backends.
#[derive(Clone, Debug)]
pub struct RingWalk {
    /// The rest's face size n.
    pub size: u32,
    /// [`ring_rest`] of the rest: 12 x [`ring_block`] entries.
    pub table: Vec<[f32; 4]>,
}

impl RingWalk {
    /// The walk's table of `rest` (the probe without the sparse set at the chain's top
    /// face).
    #[must_use]
    pub fn new(rest: &Cubemap) -> Self {
        RingWalk {
            size: rest.size,
            table: ring_rest(rest),
        }
    }
}

/// Entries per face of [`ring_rest`] for a rest of face `n`: n + 2 rows of n + 1 (the n
/// rows' differences, the last row's prefix sums, the rows' totals).
#[must_use]
pub fn ring_block(n: usize) -> usize {
    (n + 2) * (n + 1)
}

/// The circle perpendicular to `r` on face `face` (`CubeFace::ALL` order) as the line
/// `ro + a ru + b rv = 0` of the face coordinates of `CubeFace::direction`:
/// `[ro, ru, rv] = [r.o, r.u, r.v]` for the face's centre o and axes u (a), v (b).
#[must_use]
pub fn face_line(face: usize, r: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = r;
    match face {
        0 => [x, -z, -y],
        1 => [-x, z, -y],
        2 => [y, x, z],
        3 => [-y, x, -z],
        4 => [z, x, -y],
        _ => [-z, -x, -y],
    }
}

/// Per output tile of a cube of face `size` (tile order of `plan::tiles::tile_cone`),
/// runs of indices into `cells` of the ring cells some texel of the tile reaches: a
/// circle perpendicular to R meets a cell only if |R . centre| <= the cell's
/// `reach_sin`, and R is within the tile's radius of its centre, so a tile keeps the
/// cells with |centre_tile . centre| <= sin(asin(reach_sin) + radius) (f64, widened by
/// 1e-6). Tested first per block of 4 x 4 tiles, then per tile from the block's list.
#[must_use]
pub fn ring_cell_runs(cells: &[RingCell], size: u32) -> TileRuns {
    use crate::plan::tiles::{collect_runs, push_run, tile_cone, tiles_per_side};
    use rayon::prelude::*;
    let per_side = tiles_per_side(size);
    let reach: Vec<(glam::DVec3, f64)> = cells
        .iter()
        .map(|c| {
            let centre = glam::Vec3::from_array(c.centre).as_dvec3();
            (centre, f64::from(c.reach_sin).clamp(0.0, 1.0).asin())
        })
        .collect();
    let keeps = |centre: glam::DVec3, radius: f64, k: usize| {
        let (c, a) = reach[k];
        centre.dot(c).abs() <= ((a + radius).min(FRAC_PI_2)).sin() + 1e-6
    };
    // Blocks of 4 x 4 tiles: the block's cone is the tile cone of a cube 4x coarser.
    let block = 4u32.min(per_side);
    let blocks = per_side / block;
    let block_size = (size / block).max(1);
    let block_lists: Vec<Vec<u32>> = (0..6 * blocks * blocks)
        .into_par_iter()
        .map(|b| {
            let (_, centre, radius) = tile_cone(b, block_size);
            (0..cells.len() as u32)
                .filter(|&k| keeps(centre, radius, k as usize))
                .collect()
        })
        .collect();
    let per_tile: Vec<Vec<[u32; 2]>> = (0..6 * per_side * per_side)
        .into_par_iter()
        .map(|t| {
            let (face, ti, tj) = (
                t / (per_side * per_side),
                t % per_side,
                (t / per_side) % per_side,
            );
            let b = (face * blocks + tj / block) * blocks + ti / block;
            let (_, centre, radius) = tile_cone(t, size);
            let mut runs: Vec<[u32; 2]> = Vec::new();
            for &k in &block_lists[b as usize] {
                if !keeps(centre, radius, k as usize) {
                    continue;
                }
                push_run(&mut runs, k, k + 1);
            }
            runs
        })
        .collect();
    collect_runs(per_tile)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_rest_holds_every_rows_antiderivative() {
        // Each row's prefix sums are the sum of the differences up to it; the last row's
        // and the totals are stored as themselves (the walk's ends).
        let n = 8usize;
        let mut rest = Cubemap::new(n as u32);
        for (k, t) in rest.texels.iter_mut().enumerate() {
            let v = ((k * 7919) % 97) as f32 * 0.25 + 1.0;
            *t = [v, 2.0 * v, 0.5 * v];
        }
        let table = ring_rest(&rest);
        let block = ring_block(n);
        assert_eq!(table.len(), 12 * block);
        let stride = n + 1;
        for copy in 0..12 {
            let (f, transposed) = (copy % 6, copy >= 6);
            let t = &table[copy * block..(copy + 1) * block];
            let mut prefix = vec![[0.0f64; 4]; stride];
            for j in 0..n {
                for x in 0..=n {
                    for c in 0..4 {
                        prefix[x][c] += f64::from(t[j * stride + x][c]);
                    }
                }
                // P_j(x) from the texels, weighted as the walk reads them.
                let mut want = [0.0f64; 4];
                for x in 0..=n {
                    for c in 0..4 {
                        let got = prefix[x][c];
                        assert!((got - want[c]).abs() <= 1e-5 * want[c].abs().max(1.0));
                    }
                    if j == n - 1 {
                        for c in 0..4 {
                            let last = f64::from(t[n * stride + x][c]);
                            assert!((last - want[c]).abs() <= 1e-5 * want[c].abs().max(1.0));
                        }
                    }
                    if x < n {
                        let (i, jj) = if transposed { (j, x) } else { (x, j) };
                        let coord = |k: usize| 2.0 * (k as f64 + 0.5) / n as f64 - 1.0;
                        let w = 1.0 / (1.0 + coord(i).powi(2) + coord(jj).powi(2));
                        let v = rest.texels[(f * n + jj) * n + i].map(f64::from);
                        for c in 0..3 {
                            want[c] += v[c] * w;
                        }
                        want[3] += w;
                    }
                }
                for c in 0..4 {
                    let total = f64::from(t[(n + 1) * stride + j][c]);
                    assert!((total - want[c]).abs() <= 1e-5 * want[c].abs());
                }
            }
        }
    }
}

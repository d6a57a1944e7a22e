//! Mip 0's check of its upsampled rest ([`CharlieLevel::passes`]): which texels are
//! walked again at full size, and which cells the check sends to a full walk.
//!
//! The upsample (`Cubemap::upsample_smooth`, Catmull-Rom by doublings) interpolates: it
//! is exact at the coarse walk's own directions and errs most between them. So each
//! cell's check texel is the one farthest from the coarse texel centres (next to the
//! midpoint between two of them on both axes), not the cell's middle: at face 512 from
//! 128 the middle texel lies half a texel from a coarse centre, where the check saw
//! almost none of the error (studio: 1.0 % of texels over 1 % off, one 54 % off).
//!
//! A failed check fails its neighbours too: every upsampled texel reads coarse texels
//! up to two away on each axis (the spline's four taps), so where the check shows
//! that the coarse walk missed something (a compact feature of the rest puts a ridge
//! as narrow as itself into the ring, along a great circle), the cells around it read
//! the same coarse texels, and the ridge runs on through them. The neighbours are found
//! across the face seams.
//!
//! [`CharlieLevel::passes`]: super::CharlieLevel::passes

use crate::math::direction::{direction_to_cube_texel, CubeFace};
use crate::texture::Cubemap;

/// Check texels per output tile side ([`check_texels`]).
pub const CHECKS_PER_TILE: u32 = 2;

/// The side of a check cell at face `size`, in texels: a tile's 1 /
/// [`CHECKS_PER_TILE`].
fn cell_side(size: u32) -> u32 {
    (crate::plan::tiles::TILE.min(size) / CHECKS_PER_TILE).max(1)
}

/// Within each run of `cell` texels from `start`, the offset of the texel whose centre
/// is farthest from every centre of the coarse face (`factor` fine texels each): the
/// coarse centres sit at `factor * c + factor / 2` in fine texel units, and the first of
/// the farthest is taken.
fn farthest_offset(start: u32, cell: u32, factor: u32) -> u32 {
    let f = f64::from(factor.max(1));
    let distance = |k: u32| {
        let x = f64::from(start + k) + 0.5;
        let c = ((x - 0.5 * f) / f).round();
        (x - (f * c + 0.5 * f)).abs()
    };
    (0..cell)
        .max_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(b.cmp(&a)))
        .unwrap_or(0)
}

/// Mip 0's check of its upsampled rest, per output tile
/// ([`CharlieLevel::passes`](super::CharlieLevel::passes)): the texels walked again at
/// full size first, one in every check cell ([`CHECKS_PER_TILE`] a tile side) of a cube
/// of face `size` whose rest was walked at face `rest_size`: the cell's texel farthest
/// from the coarse texel centres (indices, face-major, row-major, ascending).
#[must_use]
pub fn check_texels(size: u32, rest_size: u32) -> Vec<u32> {
    let cell = cell_side(size);
    let factor = size / rest_size.clamp(1, size.max(1));
    let pick: Vec<bool> = (0..size)
        .map(|k| {
            let start = k - k % cell;
            k - start == farthest_offset(start, cell.min(size - start), factor)
        })
        .collect();
    let mut list = Vec::new();
    for f in 0..6 {
        for j in 0..size {
            for i in 0..size {
                if pick[i as usize] && pick[j as usize] {
                    list.push((f * size + j) * size + i);
                }
            }
        }
    }
    list
}

/// The texels of every check cell (a tile's 1 / [`CHECKS_PER_TILE`] a side, face
/// `size`) where a check texel's full-size rest `fine` differs from the upsampled
/// `coarse` by more than `tolerance` of the texel's whole value `total` (luminance), or
/// that is next to such a cell (the eight around it, across the seams), the check
/// texels themselves left out (they are exact): an estimate, per cell, of the
/// upsample's error against the walk it replaces. Listed cell by cell.
#[must_use]
pub fn failed_tiles(
    checks: &[u32],
    fine: &[[f32; 3]],
    coarse: &Cubemap,
    total: &Cubemap,
    tolerance: f64,
) -> Vec<u32> {
    use crate::texture::equirect::LUMINANCE;
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let size = coarse.size;
    let cell = cell_side(size);
    let per_side = size.div_ceil(cell);
    let cell_of = |k: u32| {
        let (f, i, j) = (k / (size * size), k % size, (k / size) % size);
        (f * per_side + j / cell) * per_side + i / cell
    };
    let mut over = vec![false; (6 * per_side * per_side) as usize];
    for (&k, v) in checks.iter().zip(fine) {
        let d = (lum(*v) - lum(coarse.texels[k as usize])).abs();
        if d > tolerance * lum(total.texels[k as usize]) {
            over[cell_of(k) as usize] = true;
        }
    }
    // Each cell over the tolerance, and its neighbours: the direction one cell away on
    // the face's plane (beyond the edge it lies on the next face) and the cell there.
    let mut failed = over.clone();
    let step = 2.0 / f64::from(per_side);
    for (c, _) in over.iter().enumerate().filter(|(_, o)| **o) {
        let c = c as u32;
        let face = CubeFace::ALL[(c / (per_side * per_side)) as usize];
        let (ci, cj) = (c % per_side, (c / per_side) % per_side);
        for (di, dj) in (-1i32..=1).flat_map(|a| (-1i32..=1).map(move |b| (a, b))) {
            let a = (f64::from(ci) + 0.5 + f64::from(di)) * step - 1.0;
            let b = (f64::from(cj) + 0.5 + f64::from(dj)) * step - 1.0;
            let (nf, ni, nj) = direction_to_cube_texel(face.direction(a, b), per_side);
            failed[((nf as u32 * per_side + nj) * per_side + ni) as usize] = true;
        }
    }
    let mut is_check = vec![false; coarse.texels.len()];
    for &k in checks {
        is_check[k as usize] = true;
    }
    // Cell by cell (each cell's texels row by row): the circles of texels side by side
    // cross the walk's table at nearly the same places, so walked in this order they
    // find it in cache (studio, face 512: the walk is ~3/4 waiting on the table).
    let mut list = Vec::new();
    for (c, _) in failed.iter().enumerate().filter(|(_, f)| **f) {
        let c = c as u32;
        let f = c / (per_side * per_side);
        let (ci, cj) = (c % per_side * cell, (c / per_side) % per_side * cell);
        for j in cj..(cj + cell).min(size) {
            for i in ci..(ci + cell).min(size) {
                let k = (f * size + j) * size + i;
                if !is_check[k as usize] {
                    list.push(k);
                }
            }
        }
    }
    list
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The check texel of each cell is the one nearest a midpoint between two coarse
    /// centres: at 4x (512 from 128) the cell's first, whose centre is half a texel from
    /// the midpoint; at 2x any (all are half a texel from a coarse centre), the first;
    /// at 8x the cell holding a coarse centre checks its last texel, next to the next
    /// midpoint.
    #[test]
    fn the_check_texel_is_the_farthest_from_the_coarse_centres() {
        assert_eq!(farthest_offset(0, 4, 4), 0);
        assert_eq!(farthest_offset(4, 4, 4), 0);
        assert_eq!(farthest_offset(0, 4, 2), 0);
        assert_eq!(farthest_offset(0, 4, 8), 0);
        assert_eq!(farthest_offset(4, 4, 8), 3);
        let list = check_texels(512, 128);
        assert_eq!(list.len(), 6 * 128 * 128);
        assert_eq!(&list[..2], &[0, 4]);
        assert!(list.windows(2).all(|w| w[0] < w[1]));
    }

    /// One cell over the tolerance fails itself and its eight neighbours, across the
    /// seam where it lies on a face's edge (the corner cell of face 0 reaches two other
    /// faces); a cube within the tolerance fails nothing.
    #[test]
    fn a_failed_cell_fails_its_neighbours_across_the_seams() {
        let size = 16;
        let coarse = Cubemap {
            size,
            texels: vec![[1.0; 3]; (6 * size * size) as usize],
        };
        let checks = check_texels(size, 4);
        let mut fine = vec![[1.0f32; 3]; checks.len()];
        assert!(failed_tiles(&checks, &fine, &coarse, &coarse, 0.01).is_empty());
        // The check of face 0's corner cell (texels 0..4 x 0..4) off by 10 %.
        fine[0] = [1.1; 3];
        let again = failed_tiles(&checks, &fine, &coarse, &coarse, 0.01);
        let faces: std::collections::BTreeSet<u32> =
            again.iter().map(|k| k / (size * size)).collect();
        assert_eq!(faces.len(), 3, "{faces:?}");
        // 4 cells of 16 texels on face 0 (the cell and three neighbours), 2 each on
        // the two faces across its edges, the corner's diagonal going to one of them:
        // 4 + 2 + 2 (or 3) cells, less one check texel each.
        let on_face0 = again.iter().filter(|&&k| k < size * size).count();
        assert_eq!(on_face0, 4 * 15);
        assert!(
            again.len() >= 8 * 15 && again.len() <= 9 * 15,
            "{}",
            again.len()
        );
    }
}

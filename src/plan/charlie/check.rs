//! Mip 0's check of its upsampled rest ([`CharlieLevel::passes`]): which texels are
//! walked again at full size, and which cells the check sends to a full walk.
//!
//! [`CharlieLevel::passes`]: super::CharlieLevel::passes

use crate::texture::Cubemap;

/// Mip 0's check of its upsampled rest, per output tile
/// ([`CharlieLevel::passes`](super::CharlieLevel::passes)): the texels walked again at
/// full size first, [`CHECKS_PER_TILE`] a side in every tile of a cube of face `size`
/// (indices, face-major, row-major, ascending).
#[must_use]
pub fn check_texels(size: u32) -> Vec<u32> {
    use crate::plan::tiles::TILE;
    let t = TILE.min(size);
    let step = (t / CHECKS_PER_TILE).max(1);
    let mut list = Vec::new();
    for f in 0..6 {
        for j in 0..size {
            for i in 0..size {
                let (ci, cj) = (i % t, j % t);
                if ci % step == step / 2 && cj % step == step / 2 {
                    list.push((f * size + j) * size + i);
                }
            }
        }
    }
    list
}

/// Check texels per output tile side ([`check_texels`]).
pub const CHECKS_PER_TILE: u32 = 2;

/// The texels of every check cell (a tile's 1 / [`CHECKS_PER_TILE`] a side, face
/// `size`) where its check texel's full-size rest `fine` differs from the upsampled
/// `coarse` by more than `tolerance` of the texel's whole value `total` (luminance), the
/// check texels themselves left out (they are exact): an estimate, per cell, of the
/// upsample's error against the walk it replaces.
#[must_use]
pub fn failed_tiles(
    checks: &[u32],
    fine: &[[f32; 3]],
    coarse: &Cubemap,
    total: &Cubemap,
    tolerance: f64,
) -> Vec<u32> {
    use crate::plan::tiles::TILE;
    use crate::texture::equirect::LUMINANCE;
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let size = coarse.size;
    let cell = (TILE.min(size) / CHECKS_PER_TILE).max(1);
    let per_side = size.div_ceil(cell);
    let cell_of = |k: u32| {
        let (f, i, j) = (k / (size * size), k % size, (k / size) % size);
        (f * per_side + j / cell) * per_side + i / cell
    };
    let mut failed = vec![false; (6 * per_side * per_side) as usize];
    for (&k, v) in checks.iter().zip(fine) {
        let d = (lum(*v) - lum(coarse.texels[k as usize])).abs();
        if d > tolerance * lum(total.texels[k as usize]) {
            failed[cell_of(k) as usize] = true;
        }
    }
    let mut is_check = vec![false; coarse.texels.len()];
    for &k in checks {
        is_check[k as usize] = true;
    }
    (0..6 * size * size)
        .filter(|&k| failed[cell_of(k) as usize] && !is_check[k as usize])
        .collect()
}

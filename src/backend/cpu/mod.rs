//! The CPU backend: one file per stage, with the stems of `shaders/*.wgsl`.

pub mod brdf_lut;
pub mod charlie;
pub mod cube_resample;
pub mod fastpow;
pub mod reference;
pub mod resample;
pub mod sh9;
pub mod sh9_cube;
pub mod specular;

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::texture::Cubemap;
use glam::DVec3;
use rayon::prelude::*;

/// A cube of `size` whose every texel is `f(direction of its centre)`, computed in
/// parallel; each texel is independent, so the result does not depend on the thread
/// count. The shared driver of every per-texel CPU kernel.
pub(crate) fn cube_from_directions(size: u32, f: impl Fn(DVec3) -> [f64; 3] + Sync) -> Cubemap {
    let texels = (0..6 * size * size)
        .into_par_iter()
        .map(|k| {
            let face = CubeFace::from_index((k / (size * size)) as usize).unwrap_or(CubeFace::PosX);
            let (i, j) = (k % size, (k / size) % size);
            f(cube_texel_direction(face, i, j, size)).map(|v| v as f32)
        })
        .collect();
    Cubemap { size, texels }
}

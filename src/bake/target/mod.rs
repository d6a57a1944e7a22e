//! Engine targets applied to a bake's products (the decisions are `plan::target`'s):
//! each engine's file transforms its products and encodes them in the form that
//! engine loads. The contract target is `bake::write::write_bake`, unchanged.

pub mod babylon;
pub mod bevy;
pub mod filament;
pub mod sample_viewer;
pub mod three;
pub mod x3dom;

use crate::bake::compute::BakeProducts;
use crate::bake::write::WrittenFile;
use crate::math::direction::{cube_texel_direction, direction_to_cube_texel, CubeFace};
use crate::plan::settings::BakeSettings;
use crate::plan::target::{mirror_direction, Axis, Target};
use crate::texture::Cubemap;
use crate::Result;
use std::path::Path;

/// The cube whose value at d is `cube`'s at d with `axis` negated: what an engine that
/// negates `axis` before its lookup must be given. A reflection of the axis-aligned
/// cube maps texel centres onto texel centres, so this is a permutation of texels
/// (x: +X and -X swap and every face's columns reverse), not a resampling.
#[must_use]
pub fn mirrored(cube: &Cubemap, axis: Axis) -> Cubemap {
    let n = cube.size;
    let mut out = Cubemap::new(n);
    for face in CubeFace::ALL {
        for j in 0..n {
            for i in 0..n {
                let d = mirror_direction(axis, cube_texel_direction(face, i, j, n));
                let (f, si, sj) = direction_to_cube_texel(d, n);
                let k = out.index(face, i, j);
                out.texels[k] = cube.get(f, si, sj);
            }
        }
    }
    out
}

/// The specular chain as `target`'s lookup must see it (mirrored where it mirrors).
#[must_use]
pub fn engine_chain(target: Target, chain: &[Cubemap]) -> Vec<Cubemap> {
    match target.mirror() {
        Some(axis) => chain.iter().map(|c| mirrored(c, axis)).collect(),
        None => chain.to_vec(),
    }
}

/// Writes `target`'s files for `products` (baked with `settings`, whose mapping is
/// the target's) into `dir`; `backend` labels the backend, `source_hash` the probe.
/// Returns the files and warnings.
///
/// # Errors
/// [`crate::Error::Io`] naming the file, [`crate::Error::Encode`].
pub fn write_target(
    target: Target,
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
    backend: &str,
    source_hash: &str,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    match target {
        Target::Contract => {
            crate::bake::write::write_bake(dir, products, settings, backend, source_hash)
        }
        Target::Three => three::write(dir, products, settings, backend, source_hash),
        Target::Babylon => babylon::write(dir, products, settings),
        Target::X3dom => x3dom::write(dir, products, settings),
        Target::Bevy => bevy::write(dir, products, settings, backend, source_hash),
        Target::SampleViewer => sample_viewer::write(dir, products, settings, backend, source_hash),
        Target::Filament => filament::write(dir, products, settings),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the contract: the mirrored cube's value at every texel direction d is
    /// the original's at the mirrored d, for every axis and an odd and even size.
    #[test]
    fn mirrored_is_the_contract_at_the_mirrored_direction() {
        for n in [1u32, 4, 5] {
            let mut c = Cubemap::new(n);
            for (k, t) in c.texels.iter_mut().enumerate() {
                *t = [k as f32, (k * 7 % 13) as f32, 1.0];
            }
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                let m = mirrored(&c, axis);
                for (face, i, j, d) in Cubemap::texel_directions(n) {
                    let (f, si, sj) = direction_to_cube_texel(mirror_direction(axis, d), n);
                    assert_eq!(m.get(face, i, j), c.get(f, si, sj));
                }
                assert_eq!(mirrored(&m, axis), c, "a reflection is its own inverse");
            }
        }
        // x: +X's first column is -X's last one.
        let mut c = Cubemap::new(2);
        let k = c.index(CubeFace::NegX, 1, 0);
        c.texels[k] = [9.0; 3];
        assert_eq!(mirrored(&c, Axis::X).get(CubeFace::PosX, 0, 0), [9.0; 3]);
    }
}

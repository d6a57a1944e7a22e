//! Cube maps and their mip chains.

use crate::math::direction::{cube_texel_direction, CubeFace};
use glam::DVec3;

/// A cube map of `size` x `size` texels per face, RGB f32, faces in KTX2 order, each
/// face row-major with row 0 first: texel (face, i, j) at `texels[(face * size + j) * size + i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cubemap {
    /// Texels per face side.
    pub size: u32,
    /// 6 * size * size texels.
    pub texels: Vec<[f32; 3]>,
}

impl Cubemap {
    /// A black cube.
    #[must_use]
    pub fn new(size: u32) -> Self {
        Cubemap {
            size,
            texels: vec![[0.0; 3]; 6 * (size * size) as usize],
        }
    }

    /// Index of texel (`face`, `i`, `j`).
    #[must_use]
    pub fn index(&self, face: CubeFace, i: u32, j: u32) -> usize {
        ((face.index() as u32 * self.size + j) * self.size + i) as usize
    }

    /// The value at (`face`, `i`, `j`).
    #[must_use]
    pub fn get(&self, face: CubeFace, i: u32, j: u32) -> [f32; 3] {
        self.texels[self.index(face, i, j)]
    }

    /// (face, i, j, unit direction) of every texel in memory order.
    pub fn texel_directions(size: u32) -> impl Iterator<Item = (CubeFace, u32, u32, DVec3)> {
        CubeFace::ALL.into_iter().flat_map(move |face| {
            (0..size).flat_map(move |j| {
                (0..size).map(move |i| (face, i, j, cube_texel_direction(face, i, j, size)))
            })
        })
    }

    /// The next mip down: each texel the mean of its 2 x 2 children (a cheap fill
    /// for a mip nothing samples; a 1-texel face stays as it is).
    #[must_use]
    pub fn downsample(&self) -> Cubemap {
        if self.size <= 1 {
            return self.clone();
        }
        let n = self.size / 2;
        let mut out = Cubemap::new(n);
        for face in CubeFace::ALL {
            for j in 0..n {
                for i in 0..n {
                    let mut acc = [0.0f32; 3];
                    for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let t = self.get(face, 2 * i + di, 2 * j + dj);
                        for c in 0..3 {
                            acc[c] += t[c];
                        }
                    }
                    let k = out.index(face, i, j);
                    out.texels[k] = acc.map(|v| v * 0.25);
                }
            }
        }
        out
    }

    /// The texels as RGBA floats (alpha 1), face after face, for a container.
    #[must_use]
    pub fn to_rgba(&self) -> Vec<f32> {
        self.texels
            .iter()
            .flat_map(|t| [t[0], t[1], t[2], 1.0])
            .collect()
    }
}

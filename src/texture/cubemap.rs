//! Cube maps and their mip chains.

use crate::math::direction::{cube_texel_direction, direction_to_cube, CubeFace};
use glam::DVec3;
use rayon::prelude::*;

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

    /// The seamless bilinear value at face coordinates (`a`, `b`) of `face`, which may
    /// lie beyond the face (up to a few texels): the point's direction is looked up on
    /// the face it falls on, bilinear between that face's texel centres (clamped at its
    /// edges).
    #[must_use]
    pub fn bilinear(&self, face: CubeFace, a: f64, b: f64) -> [f32; 3] {
        let (f, a, b) = direction_to_cube(face.direction(a, b));
        let n = f64::from(self.size);
        let u = ((a + 1.0) * 0.5 * n - 0.5).clamp(0.0, n - 1.0);
        let v = ((b + 1.0) * 0.5 * n - 0.5).clamp(0.0, n - 1.0);
        let (i0, j0) = (u.floor() as u32, v.floor() as u32);
        let (i1, j1) = ((i0 + 1).min(self.size - 1), (j0 + 1).min(self.size - 1));
        let (tu, tv) = (u - f64::from(i0), v - f64::from(j0));
        let mut out = [0.0f32; 3];
        for (i, j, w) in [
            (i0, j0, (1.0 - tu) * (1.0 - tv)),
            (i1, j0, tu * (1.0 - tv)),
            (i0, j1, (1.0 - tu) * tv),
            (i1, j1, tu * tv),
        ] {
            let t = self.get(f, i, j);
            for c in 0..3 {
                out[c] += (f64::from(t[c]) * w) as f32;
            }
        }
        out
    }

    /// This cube interpolated to face `size` (a multiple of its own) by Catmull-Rom
    /// splines in each face's (a, b): exact for constants, third order for smooth
    /// functions (a GGX mip whose lobe spans >= 8 texels of this cube is reproduced to
    /// ~0.04 % of a sun's peak, 1-D worst case). The taps beyond a face's edge are read
    /// from the neighbouring face ([`Cubemap::bilinear`]), so the result is seamless.
    /// Negative lobes of the spline are clamped at 0.
    ///
    /// By doublings: each step's taps beyond the seams are read where the function is
    /// twice as smooth in texels as the last step's (a direct 4x step weights its outer
    /// taps, read by a bilinear lookup across the seam, by up to 0.43; measured 3x the
    /// seam error of two 2x steps).
    #[must_use]
    pub fn upsample_smooth(&self, size: u32) -> Cubemap {
        let mut cube = self.upsample_2x(size);
        while cube.size < size {
            cube = cube.upsample_2x(size);
        }
        cube
    }

    /// One step of [`Cubemap::upsample_smooth`]: to twice the face, or `size` if smaller.
    fn upsample_2x(&self, size: u32) -> Cubemap {
        let n = self.size as usize;
        let size = size.min(2 * self.size);
        if size <= self.size || n == 0 {
            return self.clone();
        }
        // Each face with a border of 2 texels, the border read across the seams.
        let p = n + 4;
        let coord = |k: usize| 2.0 * (k as f64 - 2.0 + 0.5) / n as f64 - 1.0;
        let padded: Vec<Vec<[f32; 3]>> = CubeFace::ALL
            .iter()
            .map(|&face| {
                (0..p * p)
                    .map(|k| {
                        let (i, j) = (k % p, k / p);
                        if (2..n + 2).contains(&i) && (2..n + 2).contains(&j) {
                            self.get(face, (i - 2) as u32, (j - 2) as u32)
                        } else {
                            self.bilinear(face, coord(i), coord(j))
                        }
                    })
                    .collect()
            })
            .collect();
        // Catmull-Rom weights of the four taps around t in [0, 1).
        let weights = |t: f64| {
            let (t2, t3) = (t * t, t * t * t);
            [
                0.5 * (-t3 + 2.0 * t2 - t),
                0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
                0.5 * (-3.0 * t3 + 4.0 * t2 + t),
                0.5 * (t3 - t2),
            ]
        };
        // Output texel k's centre in this cube's texel units u: the first of its four
        // taps (padded index of floor(u) - 1) and their weights.
        let ratio = f64::from(size) / n as f64;
        let taps: Vec<(usize, [f64; 4])> = (0..size)
            .map(|k| {
                let u = (f64::from(k) + 0.5) / ratio - 0.5;
                let i = u.floor();
                ((i + 2.0) as usize - 1, weights(u - i))
            })
            .collect();
        Cubemap::from_rows(size, |face, j, texels| {
            let face = &padded[face.index()];
            let (j0, wj) = taps[j as usize];
            for (texel, &(i0, wi)) in texels.iter_mut().zip(&taps) {
                let mut acc = [0.0f64; 3];
                for (dj, w_j) in wj.iter().enumerate() {
                    for (di, w_i) in wi.iter().enumerate() {
                        let t = face[(j0 + dj) * p + i0 + di];
                        let w = w_i * w_j;
                        for c in 0..3 {
                            acc[c] += f64::from(t[c]) * w;
                        }
                    }
                }
                *texel = acc.map(|v| v.max(0.0) as f32);
            }
        })
    }

    /// A cube of face `size` whose rows are filled side by side: `row(face, j, texels)`
    /// writes row `j` of `face` (each texel's value depends on its own inputs only, so
    /// the result does not depend on the thread count).
    pub fn from_rows(size: u32, row: impl Fn(CubeFace, u32, &mut [[f32; 3]]) + Sync) -> Cubemap {
        let mut out = Cubemap::new(size);
        let s = (size as usize).max(1);
        out.texels
            .par_chunks_mut(s)
            .enumerate()
            .for_each(|(k, texels)| row(CubeFace::ALL[k / s], (k % s) as u32, texels));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `f` at every texel centre of a cube of face `n`.
    fn sampled(n: u32, f: impl Fn(DVec3) -> f64) -> Cubemap {
        let mut c = Cubemap::new(n);
        for (face, i, j, d) in Cubemap::texel_directions(n) {
            let k = c.index(face, i, j);
            c.texels[k] = [f(d) as f32, 1.0, 0.5 * f(-d) as f32];
        }
        c
    }

    /// A smooth lobe 8 coarse texels wide is interpolated to 2x and 4x within a small
    /// fraction of its peak everywhere, the texels along the seams and at the corners
    /// included (the taps there are read across the seam), and a constant exactly.
    #[test]
    fn upsample_smooth_follows_a_smooth_lobe_across_the_seams() {
        // Centred near a cube corner, so every seam near the peak is crossed.
        let axis = DVec3::new(1.0, 0.9, 0.8).normalize();
        let n = 32;
        // Width: 8 texels of the 32 face (each ~ pi / 64 rad).
        let width = 8.0 * std::f64::consts::FRAC_PI_2 / f64::from(n);
        let lobe = |d: DVec3| (-(d.dot(axis).clamp(-1.0, 1.0).acos() / width).powi(2)).exp();
        let coarse = sampled(n, lobe);
        for up in [2, 4] {
            let got = coarse.upsample_smooth(n * up);
            let want = sampled(n * up, lobe);
            let mut worst = (0.0f64, 0u32);
            for (face, i, j, _) in Cubemap::texel_directions(n * up) {
                let k = got.index(face, i, j);
                for c in 0..3 {
                    let e = f64::from((got.texels[k][c] - want.texels[k][c]).abs());
                    if e > worst.0 {
                        let s = n * up - 1;
                        worst = (e, i.min(j).min(s - i).min(s - j));
                    }
                }
            }
            println!(
                "x{up}: worst error {:.2e} of the peak, {} texels from a seam",
                worst.0, worst.1
            );
            let mut inner = 0.0f64;
            for (face, i, j, _) in Cubemap::texel_directions(n * up) {
                let s = n * up - 1;
                if i.min(j).min(s - i).min(s - j) >= 3 * up {
                    let k = got.index(face, i, j);
                    inner = inner.max(f64::from((got.texels[k][0] - want.texels[k][0]).abs()));
                }
            }
            println!("  away from seams: {inner:.2e}");
            assert!(inner < 3e-4, "x{up}: {inner} away from the seams");
            assert!(worst.0 < 1e-3, "x{up}: {worst:?}");
        }
        let flat = Cubemap {
            size: 8,
            texels: vec![[2.5, 0.25, 1.0]; 6 * 64],
        };
        assert!(flat
            .upsample_smooth(32)
            .texels
            .iter()
            .all(|t| (0..3).all(|c| (t[c] - [2.5, 0.25, 1.0][c]).abs() < 1e-6)));
    }
}

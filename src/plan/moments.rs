//! Where a pyramid texel's light lies within it: the first and second moments of its
//! directions over its light and over its area (what `plan::certify` estimates each
//! term's error from), and the top level's texels' own, from one face's table.

use crate::math::direction::{cube_texel_coord, CubeFace};
use crate::texture::equirect::LUMINANCE;
use glam::DVec3;
use rayon::prelude::*;

/// Where a merged texel's radiance lies within it, and where its area does: about the
/// texel's direction c, the first and second moments of d - c over its luminance x solid
/// angle and over its solid angle (d over the top level's texels it covers, each
/// uniform over its own solid angle, `TopTexels`). A kernel K(R.d) is a function of x = R.(d - c) alone,
/// so these give x's mean and mean square under either weight (`plan::certify`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightMoments {
    /// E[d - c] (3) then E[(d - c)(d - c)^T] (xx, yy, zz, xy, xz, yz) over the light.
    pub light: [f32; 9],
    /// The same over the solid angle.
    pub area: [f32; 9],
}

/// The pyramid's texels as `plan::source::SourceSet` holds them (directions, radiance x
/// solid angle, solid angle), every level concatenated.
#[derive(Clone, Copy)]
pub(crate) struct Texels<'a> {
    /// Direction components.
    pub dir: &'a [Vec<f32>; 3],
    /// Radiance x solid angle, RGB.
    pub weighted: &'a [Vec<f32>; 3],
    /// Solid angle.
    pub omega: &'a [f32],
}

/// `SourcePyramid::light_moments` of every texel below the top level (in
/// `SourcePyramid::all`'s order, less the top level): the top level's texels' sums of
/// w, w E[d] and w E[d d^T] (E over each texel's own solid angle, `TopTexels`) for
/// w = luminance x solid angle and w = solid angle, summed up the levels (a texel's four
/// children are consecutive in the Morton order), then each texel's moments about its
/// direction. Level 1's sums are taken from the top level as they are read, so no
/// top-sized table is held.
pub(crate) fn light_moments(
    all: Texels<'_>,
    sizes: &[u32],
    top_texels: &TopTexels,
) -> Vec<LightMoments> {
    /// Sums of w, w d, w d d^T (xx, yy, zz, xy, xz, yz) for the light, then the area.
    type Sums = [[f64; 10]; 2];
    let lum = |k: usize| {
        (0..3)
            .map(|c| LUMINANCE[c] * f64::from(all.weighted[c][k]))
            .sum::<f64>()
    };
    let of_texel = |k: usize| -> Sums {
        let raw = top_texels.raw(k);
        let (l, w) = (lum(k), f64::from(all.omega[k]));
        [raw.map(|t| l * t), raw.map(|t| w * t)]
    };
    let add4 = |c: [Sums; 4]| -> Sums {
        std::array::from_fn(|a| std::array::from_fn(|t| c.iter().map(|s| s[a][t]).sum()))
    };
    let offsets = crate::plan::tiles::level_offsets(sizes);
    let top = sizes.first().map_or(0, |&n| 6 * (n * n) as usize);
    let mut out = vec![LightMoments::default(); all.omega.len() - top];
    let mut sums: Vec<Sums> = Vec::new();
    for l in 1..sizes.len() {
        let base = offsets[l] as usize;
        let count = (offsets[l + 1] - offsets[l]) as usize;
        sums = (0..count)
            .into_par_iter()
            .map(|i| {
                add4(std::array::from_fn(|c| {
                    if l == 1 {
                        of_texel(4 * i + c)
                    } else {
                        sums[4 * i + c]
                    }
                }))
            })
            .collect();
        out[base - top..base - top + count]
            .par_iter_mut()
            .zip(&sums)
            .enumerate()
            .for_each(|(i, (m, s))| {
                let c = [0, 1, 2].map(|a| f64::from(all.dir[a][base + i]));
                *m = moments_about(c, s);
            });
    }
    out
}

/// The top level's texels' own moments over their solid angle, from one face's table:
/// every face is a signed permutation P of the frame (a, b, 1) (`CubeFace::direction`),
/// so a texel's moments are P m and P M P^T of its place's on the face.
pub(crate) struct TopTexels {
    n: u32,
    /// Per (i, j) (row-major): about its centre direction in the face's frame, the
    /// first moment (3) and the second (xx, yy, zz, xy, xz, yz) of d - c over its solid
    /// angle (3 x 3 Gauss-Legendre in a, b, weighted by the density (1 + a^2 + b^2)^-3/2).
    local: Vec<[f32; 9]>,
}

impl TopTexels {
    pub(crate) fn new(n: u32) -> Self {
        let g = [
            (-(0.6f64.sqrt()), 5.0 / 9.0),
            (0.0, 8.0 / 9.0),
            (0.6f64.sqrt(), 5.0 / 9.0),
        ];
        let local = (0..n * n)
            .into_par_iter()
            .map(|k| {
                let (i, j) = (k % n, k / n);
                let h = 1.0 / f64::from(n);
                let (ac, bc) = (cube_texel_coord(i, n), cube_texel_coord(j, n));
                let c = DVec3::new(ac, bc, 1.0).normalize();
                let (mut sw, mut m1, mut m2) = (0.0, DVec3::ZERO, [0.0f64; 6]);
                for &(x, wx) in &g {
                    for &(y, wy) in &g {
                        let v = DVec3::new(ac + h * x, bc + h * y, 1.0);
                        let w = wx * wy * v.length_squared().powf(-1.5);
                        let e = v.normalize() - c;
                        sw += w;
                        m1 += w * e;
                        let p = [
                            e.x * e.x,
                            e.y * e.y,
                            e.z * e.z,
                            e.x * e.y,
                            e.x * e.z,
                            e.y * e.z,
                        ];
                        for t in 0..6 {
                            m2[t] += w * p[t];
                        }
                    }
                }
                let m1 = m1 / sw;
                let mut out = [0.0f32; 9];
                out[..3].copy_from_slice(&m1.to_array().map(|v| v as f32));
                for t in 0..6 {
                    out[3 + t] = (m2[t] / sw) as f32;
                }
                out
            })
            .collect();
        TopTexels { n, local }
    }

    /// Top-level texel `k`'s [1, E[d], E[d d^T]] over its solid angle (about the origin).
    pub(crate) fn raw(&self, k: usize) -> [f64; 10] {
        let n = self.n as usize;
        let (face, morton) = (k / (n * n), k % (n * n));
        let compact = |mut x: u64| {
            x &= 0x5555_5555;
            x = (x | (x >> 1)) & 0x3333_3333;
            x = (x | (x >> 2)) & 0x0f0f_0f0f;
            x = (x | (x >> 4)) & 0x00ff_00ff;
            ((x | (x >> 8)) & 0x0000_ffff) as u32
        };
        let (i, j) = (compact(morton as u64), compact(morton as u64 >> 1));
        let face = CubeFace::ALL[face];
        let m = self.local[j as usize * n + i as usize].map(f64::from);
        // P's columns: the images of a, b and the face's normal.
        let o = face.direction(0.0, 0.0);
        let p = glam::DMat3::from_cols(
            face.direction(1.0, 0.0) - o,
            face.direction(0.0, 1.0) - o,
            o,
        );
        let c = p * DVec3::new(
            cube_texel_coord(i, self.n),
            cube_texel_coord(j, self.n),
            1.0,
        )
        .normalize();
        let m1 = p * DVec3::new(m[0], m[1], m[2]);
        let m2 = p
            * glam::DMat3::from_cols_array(&[m[3], m[6], m[7], m[6], m[4], m[8], m[7], m[8], m[5]])
            * p.transpose();
        // About the origin: E[d] = c + m1, E[d d^T] = M2 + c m1^T + m1 c^T + c c^T.
        let (e, c, m1) = (c + m1, c.to_array(), m1.to_array());
        let outer = |a: usize, b: usize| m2.col(b)[a] + c[a] * m1[b] + m1[a] * c[b] + c[a] * c[b];
        [
            1.0,
            e.x,
            e.y,
            e.z,
            outer(0, 0),
            outer(1, 1),
            outer(2, 2),
            outer(0, 1),
            outer(0, 2),
            outer(1, 2),
        ]
    }
}

/// [`LightMoments`] about `c` from the light's and the area's sums (see `light_moments`):
/// about c the second moment is E[d d^T] - c E[d]^T - E[d] c^T + c c^T.
fn moments_about(c: [f64; 3], s: &[[f64; 10]; 2]) -> LightMoments {
    let of = |v: &[f64; 10]| -> [f32; 9] {
        if v[0].is_nan() || v[0] <= 0.0 {
            return [0.0; 9];
        }
        let e = |t: usize| v[t] / v[0];
        let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        let mut out = [0.0f32; 9];
        for a in 0..3 {
            out[a] = (e(1 + a) - c[a]) as f32;
        }
        for (t, &(a, b)) in pairs.iter().enumerate() {
            out[3 + t] = (e(4 + t) - c[a] * e(1 + b) - c[b] * e(1 + a) + c[a] * c[b]) as f32;
        }
        out
    };
    LightMoments {
        light: of(&s[0]),
        area: of(&s[1]),
    }
}

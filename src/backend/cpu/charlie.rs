//! The Charlie (sheen) prefilter on the CPU (plan and derivation in `plan::charlie`;
//! the GPU twin is `shaders/charlie.wgsl`). f32 arithmetic in the WGSL kernel's order,
//! so the two backends differ only in rounding.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernel"
)]

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::charlie::{frame, kernel_unnormalised, CharlieLevel};
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::texture::Cubemap;
use rayon::prelude::*;

/// Index into a [`Cubemap`] of face size `n` (face-major, row-major) of the texel that
/// `d` falls in (the Vulkan face-selection rule of `math::direction::direction_to_cube`,
/// in f32 as the WGSL kernel does it).
#[must_use]
pub fn lookup_index(d: [f32; 3], n: u32) -> usize {
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if d[0] >= 0.0 {
            (0, -d[2], -d[1], ax)
        } else {
            (1, d[2], -d[1], ax)
        }
    } else if ay >= az {
        if d[1] >= 0.0 {
            (2, d[0], d[2], ay)
        } else {
            (3, d[0], -d[2], ay)
        }
    } else if d[2] >= 0.0 {
        (4, d[0], -d[1], az)
    } else {
        (5, -d[0], -d[1], az)
    };
    let nf = n as f32;
    let idx = |c: f32| (((c / ma + 1.0) * 0.5 * nf).floor().max(0.0) as u32).min(n - 1);
    ((face * n + idx(tc)) * n + idx(sc)) as usize
}

/// One texel of a mip >= 1: the kernel-weighted mean over the plan's pyramid level,
/// the sparse set added to the numerator.
#[must_use]
pub fn charlie_texel(
    src: &SourceSet,
    sun: &SourceSet,
    level: &CharlieLevel,
    r: [f32; 3],
) -> [f32; 3] {
    let half_k = level.half_k as f32;
    let mut num = [0.0f32; 3];
    let mut den = 0.0f32;
    for k in 0..src.len() {
        let mu = r[0] * src.dir[0][k] + r[1] * src.dir[1][k] + r[2] * src.dir[2][k];
        let w = kernel_unnormalised(mu, half_k);
        den += w * src.omega[k];
        for c in 0..3 {
            num[c] += w * src.weighted[c][k];
        }
    }
    for k in 0..sun.len() {
        let mu = r[0] * sun.dir[0][k] + r[1] * sun.dir[1][k] + r[2] * sun.dir[2][k];
        let w = kernel_unnormalised(mu, half_k);
        for c in 0..3 {
            num[c] += w * sun.weighted[c][k];
        }
    }
    num.map(|v| v / den)
}

/// One texel of mip 0: the mean of the specular level 0 (`top`) along the great circle
/// perpendicular to `r`, at the plan's points (uniform in azimuth, nearest texel).
#[must_use]
pub fn ring_texel(top: &Cubemap, level: &CharlieLevel, r: [f32; 3]) -> [f32; 3] {
    let (t, b) = frame(r);
    let n = level.ring_points;
    let step = std::f32::consts::TAU / n as f32;
    let mut acc = [0.0f32; 3];
    for k in 0..n {
        let phi = step * (k as f32 + 0.5);
        let (s, c) = phi.sin_cos();
        let d = [0, 1, 2].map(|i| t[i] * c + b[i] * s);
        let v = top.texels[lookup_index(d, top.size)];
        for ch in 0..3 {
            acc[ch] += v[ch];
        }
    }
    acc.map(|v| v / n as f32)
}

/// The Charlie-prefiltered mip `level` from the sources (the pyramid without the sparse
/// set, and the sparse set) or, for mip 0, from the specular chain's level 0 `top`.
/// Each texel is independent (no thread-count dependence).
#[must_use]
pub fn prefilter_charlie(
    pyramid: &SourcePyramid,
    sun: &SourceSet,
    top: &Cubemap,
    level: &CharlieLevel,
) -> Cubemap {
    let size = level.size;
    // The one pyramid level the lobes read (`plan::charlie`); the ring reads `top`.
    let src = if level.is_ring() {
        SourceSet::default()
    } else {
        pyramid.level(level.source_level as usize)
    };
    let texels = (0..6 * size * size)
        .into_par_iter()
        .map(|k| {
            let face = CubeFace::ALL[(k / (size * size)) as usize];
            let (i, j) = (k % size, (k / size) % size);
            let d = cube_texel_direction(face, i, j, size).as_vec3().to_array();
            if level.is_ring() {
                ring_texel(top, level, d)
            } else {
                charlie_texel(&src, sun, level, d)
            }
        })
        .collect();
    Cubemap { size, texels }
}

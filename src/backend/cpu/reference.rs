//! The brute-force reference (`--quality reference`): f64, every source texel, the
//! contract's integrals with the probe constant over each of its texels. Slow but
//! exact up to the stated sub-sampling; the measure every fast path is tested against.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernels and the formulas"
)]

use crate::backend::cpu::cube_from_directions;
use crate::bake::plan::SpecularLevel;
use crate::math::brdf::d_ggx;
use crate::math::direction::{
    direction_to_equirect_texel, equirect_direction, CubeFace, EquirectLocator,
};
use crate::math::sh::{sh9_basis, IRRADIANCE_BAND_FACTOR};
use crate::math::solid_angle::{cube_rect_solid_angle, equirect_texel_solid_angle};
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// A probe as weighted point samples: direction, radiance and solid angle of every
/// (sub-)texel centre.
struct Samples {
    dirs: Vec<DVec3>,
    radiance: Vec<[f64; 3]>,
    weight: Vec<f64>,
}

/// Each probe texel split into `sub` x `sub` parts, each its own sample.
fn probe_samples(probe: &Equirect, sub: u32) -> Samples {
    let (w, h) = (probe.width, probe.height);
    let (ws, hs) = (w * sub, h * sub);
    let mut s = Samples {
        dirs: vec![],
        radiance: vec![],
        weight: vec![],
    };
    for y in 0..hs {
        let dw = equirect_texel_solid_angle(y, ws, hs);
        for x in 0..ws {
            let t = probe.texels[((y / sub) * w + x / sub) as usize];
            s.dirs.push(equirect_direction(
                (f64::from(x) + 0.5) / f64::from(ws),
                (f64::from(y) + 0.5) / f64::from(hs),
            ));
            s.radiance.push(t.map(f64::from));
            s.weight.push(dw);
        }
    }
    s
}

/// Level 0: the box (area) resample of the probe over each cube texel's footprint.
/// Each cube texel is split into s x s parts with exact solid angles, each looked up in
/// the (piecewise-constant) probe at its centre; s makes the parts at most a quarter of
/// a probe texel wide, so the only error is at probe-texel borders inside a cube texel.
#[must_use]
pub fn area_resample(probe: &Equirect, size: u32) -> Cubemap {
    area_resample_masked(probe, size, None).0
}

/// [`area_resample`], and in the same pass (same sub-cells, same lookups) the resample
/// of the probe with the texels flagged in `sparse` taken as black, for the fast path's
/// source. The second cube is `None` without a mask.
#[must_use]
pub fn area_resample_masked(
    probe: &Equirect,
    size: u32,
    sparse: Option<&[bool]>,
) -> (Cubemap, Option<Cubemap>) {
    let s = (4 * probe.width).div_ceil(4 * size).clamp(2, 64);
    let cells = size * s;
    let n = f64::from(cells);
    // The sub-cells' exact solid angles are the same on all six faces: tabulate them once
    // (up to 4M cells, 32 MiB; beyond that they are computed where used).
    let coord = |k: u32| 2.0 * f64::from(k) / n - 1.0;
    let cell_dw = |ci: u32, cj: u32| {
        cube_rect_solid_angle(coord(ci), coord(ci + 1), coord(cj), coord(cj + 1))
    };
    let dw_table: Vec<f64> = if u64::from(cells) * u64::from(cells) <= 1 << 22 {
        (0..cells * cells)
            .into_par_iter()
            .map(|k| cell_dw(k % cells, k / cells))
            .collect()
    } else {
        Vec::new()
    };
    let locator = EquirectLocator::new(probe.width, probe.height);
    let both: Vec<([f32; 3], [f32; 3])> = (0..6 * size * size)
        .into_par_iter()
        .map(|k| {
            let face = CubeFace::from_index((k / (size * size)) as usize).unwrap_or(CubeFace::PosX);
            let (i, j) = (k % size, (k / size) % size);
            let mut acc = [0.0f64; 3];
            let mut rest = [0.0f64; 3];
            let mut total = 0.0;
            // Neighbouring sub-cells fall in the same or a neighbouring probe texel: each
            // lookup starts from the last one.
            let mut guess = None;
            for sj in 0..s {
                for si in 0..s {
                    let (ci, cj) = (i * s + si, j * s + sj);
                    let dw = dw_table
                        .get((cj * cells + ci) as usize)
                        .copied()
                        .unwrap_or_else(|| cell_dw(ci, cj));
                    let d = face.direction(
                        0.5 * (coord(ci) + coord(ci + 1)),
                        0.5 * (coord(cj) + coord(cj + 1)),
                    );
                    let (x, y) = match guess {
                        Some(g) => locator.locate(d, g),
                        None => {
                            direction_to_equirect_texel(d.normalize(), probe.width, probe.height)
                        }
                    };
                    guess = Some((x, y));
                    let idx = (y * probe.width + x) as usize;
                    let t = probe.texels[idx];
                    let keep = sparse.is_none_or(|m| !m[idx]);
                    for c in 0..3 {
                        let v = f64::from(t[c]) * dw;
                        acc[c] += v;
                        if keep {
                            rest[c] += v;
                        }
                    }
                    total += dw;
                }
            }
            (
                acc.map(|v| (v / total) as f32),
                rest.map(|v| (v / total) as f32),
            )
        })
        .collect();
    let full = Cubemap {
        size,
        texels: both.iter().map(|b| b.0).collect(),
    };
    let rest = sparse.map(|_| Cubemap {
        size,
        texels: both.iter().map(|b| b.1).collect(),
    });
    (full, rest)
}

/// Levels >= 1: P(R) = Integral L D(h) max(R.l, 0) dl / Integral D(h) max(R.l, 0) dl with
/// n = v = R, summed over every probe texel. Probe texels are sub-sampled when the lobe
/// is narrow against them (sub = ceil(2 texel angle / alpha), at most 16).
#[must_use]
pub fn specular(probe: &Equirect, level: &SpecularLevel) -> Cubemap {
    let texel_angle = PI / f64::from(probe.height);
    let sub = ((2.0 * texel_angle / level.alpha.max(1e-6)).ceil() as u32).clamp(1, 16);
    let s = probe_samples(probe, sub);
    let alpha = level.alpha;
    cube_from_directions(level.size, |r| {
        let mut num = [0.0f64; 3];
        let mut den = 0.0;
        for k in 0..s.dirs.len() {
            let l = s.dirs[k];
            let r_dot_l = r.dot(l);
            if r_dot_l <= 0.0 {
                continue;
            }
            let h = (l + r).normalize();
            let w = d_ggx(r.dot(h), alpha) * r_dot_l * s.weight[k];
            den += w;
            for c in 0..3 {
                num[c] += s.radiance[k][c] * w;
            }
        }
        if den > 0.0 {
            num.map(|v| v / den)
        } else {
            [0.0; 3]
        }
    })
}

/// Irradiance I(n) = (1/pi) Integral L max(n.l, 0) dl over every probe texel (2 x 2
/// sub-samples below 64 rows). The sum is normalised by its own weight, whose exact
/// value (1/pi) Integral max(n.l, 0) dl is 1: that removes the quadrature's error on the
/// horizon kink from the furnace (a constant probe gives exactly that constant) and
/// changes other probes by at most the same ~1e-5.
#[must_use]
pub fn irradiance(probe: &Equirect, size: u32) -> Cubemap {
    let sub = if probe.height < 64 { 2 } else { 1 };
    let s = probe_samples(probe, sub);
    cube_from_directions(size, |n| {
        let mut acc = [0.0f64; 3];
        let mut total = 0.0;
        for k in 0..s.dirs.len() {
            let w = n.dot(s.dirs[k]).max(0.0) * s.weight[k];
            total += w;
            for c in 0..3 {
                acc[c] += s.radiance[k][c] * w;
            }
        }
        acc.map(|v| v / total)
    })
}

/// The contract's SH9 irradiance coefficients of the piecewise-constant probe, exact:
/// every basis function is a polynomial of degree <= 2 in (x, y, z), whose integral over
/// a lat-long texel has a closed form. Also used by the fast path (it is cheap).
#[must_use]
pub fn sh9_exact(probe: &Equirect) -> [[f64; 3]; 9] {
    let (w, h) = (probe.width as usize, probe.height as usize);
    // phi-part integrals per column: [1, cos, sin, cos^2, sin^2, sin cos].
    let col: Vec<[f64; 6]> = (0..w)
        .map(|x| {
            let p0 = 2.0 * PI * (x as f64 / w as f64 - 0.5);
            let p1 = 2.0 * PI * ((x + 1) as f64 / w as f64 - 0.5);
            let f = |p: f64| {
                [
                    p,
                    p.sin(),
                    -p.cos(),
                    p / 2.0 + (2.0 * p).sin() / 4.0,
                    p / 2.0 - (2.0 * p).sin() / 4.0,
                    p.sin().powi(2) / 2.0,
                ]
            };
            let (a, b) = (f(p0), f(p1));
            std::array::from_fn(|k| b[k] - a[k])
        })
        .collect();
    let mut coeffs = [[0.0f64; 3]; 9];
    for y in 0..h {
        let t0 = PI * y as f64 / h as f64;
        let t1 = PI * (y + 1) as f64 / h as f64;
        // theta-part integrals (with the sin theta of dw):
        // [sin, cos sin, sin^2, sin^3, cos sin^2, cos^2 sin]
        let f = |t: f64| {
            let (s, c) = t.sin_cos();
            [
                -c,
                s * s / 2.0,
                t / 2.0 - (2.0 * t).sin() / 4.0,
                -c + c * c * c / 3.0,
                s * s * s / 3.0,
                -c * c * c / 3.0,
            ]
        };
        let (a, b) = (f(t0), f(t1));
        let th: [f64; 6] = std::array::from_fn(|k| b[k] - a[k]);
        for (x, p) in col.iter().enumerate() {
            // x = sin cos(phi), y = cos(theta), z = sin sin(phi).
            let one = th[0] * p[0];
            let iy = th[1] * p[0];
            let iz = th[2] * p[2];
            let ix = th[2] * p[1];
            let ixy = th[4] * p[1];
            let iyz = th[4] * p[2];
            let izz = th[3] * p[4];
            let ixz = th[3] * p[5];
            let ixx = th[3] * p[3];
            let iyy = th[5] * p[0];
            let basis_integrals = [
                0.282095 * one,
                0.488603 * iy,
                0.488603 * iz,
                0.488603 * ix,
                1.092548 * ixy,
                1.092548 * iyz,
                0.315392 * (3.0 * izz - one),
                1.092548 * ixz,
                0.546274 * (ixx - iyy),
            ];
            let t = probe.texels[y * w + x];
            for k in 0..9 {
                for c in 0..3 {
                    coeffs[k][c] += f64::from(t[c]) * basis_integrals[k];
                }
            }
        }
    }
    for k in 0..9 {
        for c in 0..3 {
            coeffs[k][c] *= IRRADIANCE_BAND_FACTOR[k];
        }
    }
    coeffs
}

/// SH9 by texel-centre quadrature (for tests of [`sh9_exact`]).
#[must_use]
pub fn sh9_midpoint(probe: &Equirect, sub: u32) -> [[f64; 3]; 9] {
    let s = probe_samples(probe, sub);
    let mut coeffs = [[0.0f64; 3]; 9];
    for k in 0..s.dirs.len() {
        let y = sh9_basis(s.dirs[k]);
        for b in 0..9 {
            for c in 0..3 {
                coeffs[b][c] += s.radiance[k][c] * y[b] * s.weight[k] * IRRADIANCE_BAND_FACTOR[b];
            }
        }
    }
    coeffs
}

//! SH9 irradiance of the piecewise-constant probe, exact (contract, "SH9"), and the
//! split the GPU twin (`shaders/sh9.wgsl`) shares.
//!
//! Every basis function is a polynomial of degree <= 2 in (x, y, z) = (sin theta cos phi,
//! cos theta, sin theta sin phi), so its integral over a lat-long texel is a product of
//! a theta part (per row) and a phi part (per column), both closed forms. The O(w h)
//! work is therefore the per-row sums S[y][q] = sum_x L(x, y) P_q(x) of the radiance
//! against the six phi integrals P = [1, cos, sin, cos^2, sin^2, sin cos] of each
//! column ([`row_sums`]; on the GPU one workgroup per row with a fixed-order tree
//! reduction, so the result is deterministic); [`combine`] finishes in f64.

#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the formulas and the WGSL kernel"
)]

use crate::math::sh::IRRADIANCE_BAND_FACTOR;
use crate::texture::Equirect;
use std::f64::consts::PI;

/// Per-row sums: `[q][channel]` for the six phi integrals.
pub type RowSums = [[f64; 3]; 6];

/// The six phi integrals of every column of a probe `w` wide.
#[must_use]
pub fn phi_integrals(w: u32) -> Vec<[f64; 6]> {
    (0..w)
        .map(|x| {
            let p0 = 2.0 * PI * (f64::from(x) / f64::from(w) - 0.5);
            let p1 = 2.0 * PI * (f64::from(x + 1) / f64::from(w) - 0.5);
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
        .collect()
}

/// The per-row sums on the CPU, in f64.
#[must_use]
pub fn row_sums(probe: &Equirect, phi: &[[f64; 6]]) -> Vec<RowSums> {
    let w = probe.width as usize;
    probe
        .texels
        .chunks(w)
        .map(|row| {
            let mut s = [[0.0f64; 3]; 6];
            for (t, p) in row.iter().zip(phi) {
                for q in 0..6 {
                    for c in 0..3 {
                        s[q][c] += f64::from(t[c]) * p[q];
                    }
                }
            }
            s
        })
        .collect()
}

/// The coefficients from the per-row sums of a probe `h` rows high.
#[must_use]
pub fn combine(rows: &[RowSums], h: u32) -> [[f64; 3]; 9] {
    let mut coeffs = [[0.0f64; 3]; 9];
    for (y, s) in rows.iter().enumerate() {
        let t0 = PI * y as f64 / f64::from(h);
        let t1 = PI * (y + 1) as f64 / f64::from(h);
        // theta-part integrals (with the sin theta of dw):
        // [sin, cos sin, sin^2, sin^3, cos sin^2, cos^2 sin]
        let f = |t: f64| {
            let (sn, cs) = t.sin_cos();
            [
                -cs,
                sn * sn / 2.0,
                t / 2.0 - (2.0 * t).sin() / 4.0,
                -cs + cs * cs * cs / 3.0,
                sn * sn * sn / 3.0,
                -cs * cs * cs / 3.0,
            ]
        };
        let (a, b) = (f(t0), f(t1));
        let th: [f64; 6] = std::array::from_fn(|k| b[k] - a[k]);
        for c in 0..3 {
            let p = |q: usize| s[q][c];
            // x = sin cos(phi), y = cos(theta), z = sin sin(phi).
            let one = th[0] * p(0);
            let iy = th[1] * p(0);
            let iz = th[2] * p(2);
            let ix = th[2] * p(1);
            let ixy = th[4] * p(1);
            let iyz = th[4] * p(2);
            let izz = th[3] * p(4);
            let ixz = th[3] * p(5);
            let ixx = th[3] * p(3);
            let iyy = th[5] * p(0);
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
            for k in 0..9 {
                coeffs[k][c] += basis_integrals[k];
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

/// The exact SH9 coefficients (contract basis, cosine convolution and 1/pi applied).
#[must_use]
pub fn sh9_exact(probe: &Equirect) -> [[f64; 3]; 9] {
    combine(&row_sums(probe, &phi_integrals(probe.width)), probe.height)
}

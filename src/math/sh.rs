//! The real spherical-harmonics basis of the contract (bands 0..2, this order and
//! normalisation) and the cosine-lobe convolution that turns a radiance projection into
//! irradiance coefficients (with the contract's 1/pi).

use glam::DVec3;
use std::f64::consts::PI;

/// The normalisation constants of Y_0..Y_8 as the contract writes them (six digits).
pub const SH9_NORM: [f64; 9] = [
    0.282095, 0.488603, 0.488603, 0.488603, 1.092548, 1.092548, 0.315392, 1.092548, 0.546274,
];

/// Y_0..Y_8 at unit direction `d` (contract, "Diffuse irradiance").
#[must_use]
pub fn sh9_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    let k = SH9_NORM;
    [
        k[0],
        k[1] * y,
        k[2] * z,
        k[3] * x,
        k[4] * x * y,
        k[5] * y * z,
        k[6] * (3.0 * z * z - 1.0),
        k[7] * x * z,
        k[8] * (x * x - y * y),
    ]
}

/// Per-coefficient factor from the radiance projection L_k = Integral L Y_k dw to the
/// contract's irradiance coefficients c_k = (A_l / pi) L_k, with the clamped-cosine
/// convolution A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4 (Ramamoorthi & Hanrahan 2001).
pub const IRRADIANCE_BAND_FACTOR: [f64; 9] = [
    1.0,
    2.0 / 3.0,
    2.0 / 3.0,
    2.0 / 3.0,
    0.25,
    0.25,
    0.25,
    0.25,
    0.25,
];

/// Evaluates sum_k c_k Y_k(d) for RGB coefficients.
#[must_use]
pub fn sh9_eval(coeffs: &[[f64; 3]; 9], d: DVec3) -> [f64; 3] {
    let y = sh9_basis(d);
    let mut out = [0.0; 3];
    for k in 0..9 {
        for c in 0..3 {
            out[c] += coeffs[k][c] * y[k];
        }
    }
    out
}

/// Sanity constant: 4 pi, the sphere's solid angle.
pub const FOUR_PI: f64 = 4.0 * PI;

// The exact projection of a piecewise-constant equirect probe, shared by the CPU and
// GPU backends (`backend::{cpu,gpu}::sh9`): they differ only in how the per-row sums
// are accumulated.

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

#[allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the formulas and the WGSL kernel"
)]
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

#[cfg(test)]
#[allow(
    clippy::needless_range_loop,
    reason = "index loops follow the formulas"
)]
mod tests {
    use super::*;
    use crate::math::direction::equirect_texel_direction;
    use crate::math::solid_angle::equirect_texel_solid_angle;

    /// Integral of f over the sphere on a fine equirect grid.
    fn sphere_integral(f: impl Fn(DVec3) -> f64) -> f64 {
        let (w, h) = (1024, 512);
        let mut s = 0.0;
        for y in 0..h {
            let dw = equirect_texel_solid_angle(y, w, h);
            for x in 0..w {
                s += f(equirect_texel_direction(x, y, w, h)) * dw;
            }
        }
        s
    }

    #[test]
    fn basis_is_orthonormal() {
        for a in 0..9 {
            for b in a..9 {
                let v = sphere_integral(|d| sh9_basis(d)[a] * sh9_basis(d)[b]);
                let want = if a == b { 1.0 } else { 0.0 };
                // The contract's 6-digit constants limit this to ~1e-5.
                assert!((v - want).abs() < 2e-5, "<Y{a}, Y{b}> = {v}");
            }
        }
    }

    #[test]
    fn constant_radiance_gives_constant_irradiance() {
        // L = 1: L_0 = 4 pi * 0.282095, c_0 = L_0, and sum c_k Y_k = 1 everywhere.
        let l0 = sphere_integral(|d| sh9_basis(d)[0]);
        let mut c = [[0.0; 3]; 9];
        c[0] = [l0 * IRRADIANCE_BAND_FACTOR[0]; 3];
        let v = sh9_eval(&c, DVec3::new(0.3, 0.4, 0.5).normalize());
        assert!((v[0] - 1.0).abs() < 1e-5, "{v:?}");
        assert!((c[0][0] - 1.0 / 0.282095).abs() < 1e-4);
    }

    #[test]
    fn band_factors_match_the_cosine_convolution() {
        // Irradiance of L = Y_k at the normal n equals A_l / pi * Y_k(n): check by direct
        // integration of (1/pi) Y_k(l) max(n.l, 0).
        let n = DVec3::new(0.2, 0.9, -0.3).normalize();
        for k in 0..9 {
            let direct = sphere_integral(|l| sh9_basis(l)[k] * n.dot(l).max(0.0)) / PI;
            let via = IRRADIANCE_BAND_FACTOR[k] * sh9_basis(n)[k];
            assert!((direct - via).abs() < 1e-4, "k={k}: {direct} vs {via}");
        }
    }
}

//! The real spherical-harmonics basis of the contract (bands 0..2, this order and
//! normalisation) and the cosine-lobe convolution that turns a radiance projection into
//! irradiance coefficients (with the contract's 1/pi).

use glam::DVec3;
use std::f64::consts::PI;

/// Y_0..Y_8 at unit direction `d` (contract, "Diffuse irradiance").
#[must_use]
pub fn sh9_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282095,
        0.488603 * y,
        0.488603 * z,
        0.488603 * x,
        1.092548 * x * y,
        1.092548 * y * z,
        0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z,
        0.546274 * (x * x - y * y),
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

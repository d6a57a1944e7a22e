//! Exact texel solid angles (steradians) of the equirect probe and the cube faces.

use std::f64::consts::PI;

/// Solid angle (sr) of an equirect row `y` of a `w` x `h` probe, per texel:
/// (2 pi / w) (cos theta_top - cos theta_bottom).
#[must_use]
pub fn equirect_texel_solid_angle(y: u32, w: u32, h: u32) -> f64 {
    let t0 = PI * f64::from(y) / f64::from(h);
    let t1 = PI * f64::from(y + 1) / f64::from(h);
    // cos t0 - cos t1 = 2 sin((t0+t1)/2) sin((t1-t0)/2): no cancellation near the poles.
    2.0 * PI / f64::from(w) * 2.0 * ((t0 + t1) * 0.5).sin() * ((t1 - t0) * 0.5).sin()
}

/// Integral of the cube face's area element dA / (1 + a^2 + b^2)^(3/2) from (0, 0) to
/// (a, b): atan(a b / sqrt(1 + a^2 + b^2)).
#[must_use]
pub fn face_area_integral(a: f64, b: f64) -> f64 {
    (a * b).atan2((1.0 + a * a + b * b).sqrt())
}

/// Exact solid angle (sr) of the face rectangle [a0, a1] x [b0, b1] (face coordinates
/// in [-1, 1]).
#[must_use]
pub fn cube_rect_solid_angle(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    face_area_integral(a1, b1) - face_area_integral(a0, b1) - face_area_integral(a1, b0)
        + face_area_integral(a0, b0)
}

/// Exact solid angle (sr) of texel (`i`, `j`) of an `n` x `n` cube face.
#[must_use]
pub fn cube_texel_solid_angle(i: u32, j: u32, n: u32) -> f64 {
    let c = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let (a0, a1, b0, b1) = (c(i), c(i + 1), c(j), c(j + 1));
    face_area_integral(a1, b1) - face_area_integral(a0, b1) - face_area_integral(a1, b0)
        + face_area_integral(a0, b0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_sums_to_four_pi() {
        for (w, h) in [(2u32, 1u32), (4, 2), (1024, 512), (16384, 8192)] {
            let sum: f64 = (0..h)
                .map(|y| equirect_texel_solid_angle(y, w, h) * f64::from(w))
                .sum();
            assert!((sum - 4.0 * PI).abs() < 1e-9, "{w}x{h}: {sum}");
        }
    }

    #[test]
    fn cube_sums_to_four_pi_and_matches_small_texel_limit() {
        for n in [1u32, 2, 7, 64, 512] {
            let mut sum = 0.0;
            for j in 0..n {
                for i in 0..n {
                    sum += cube_texel_solid_angle(i, j, n);
                }
            }
            sum *= 6.0;
            assert!((sum - 4.0 * PI).abs() < 1e-9, "n={n}: {sum}");
        }
        // A small texel's solid angle tends to dA cos / r^2 at its centre.
        let n = 4096;
        let (i, j) = (100, 3000);
        let a = 2.0 * (f64::from(i) + 0.5) / f64::from(n) - 1.0;
        let b = 2.0 * (f64::from(j) + 0.5) / f64::from(n) - 1.0;
        let approx = (2.0 / f64::from(n)).powi(2) / (1.0 + a * a + b * b).powf(1.5);
        let exact = cube_texel_solid_angle(i, j, n);
        assert!((exact / approx - 1.0).abs() < 1e-6);
    }
}

//! A branch-free f32 `x^y` for the CPU kernels' inner loops (the Charlie lobes' K(mu)):
//! written so that a loop over a fixed lane count vectorises (no libm call, no branch),
//! which `f32::powf` does not. Accuracy: relative error <= 2e-6 + 2e-7 |y log2 x| for
//! results above 2^-126 (tested below against `f64::powf`): the exponent y log2 x is
//! an f32, so its rounding grows with it; where it is large the result is small (at
//! |y log2 x| = 10, 2^-10 of the base's 1, and 4e-6 relative). The GPU's `pow` is its
//! own approximation
//! (WGSL promises no better than 2 ULP of exp2 and log2), so the backends still differ
//! only in rounding.

/// log2(x) for x > 0 normal: x = 2^e m, m in [sqrt(1/2), sqrt(2)), and
/// log2(m) = (2 / ln 2) atanh(t), t = (m - 1) / (m + 1), |t| <= 0.172, by its series
/// to t^9 (the next term, t^11 / 11, is < 4e-10): relative accuracy near x = 1, where
/// the kernel's base 1 - mu sits, comes from the factor t.
#[inline(always)]
#[must_use]
pub fn log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Branch-free: halve m (and bump e) when m >= sqrt(2).
    let big = m >= std::f32::consts::SQRT_2;
    m = if big { 0.5 * m } else { m };
    e += i32::from(big);
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = 1.0 + t2 * (1.0 / 3.0 + t2 * (0.2 + t2 * (1.0 / 7.0 + t2 * (1.0 / 9.0))));
    e as f32 + 2.0 * std::f32::consts::LOG2_E * t * series
}

/// 2^y for y in [-126, 127] (clamped there): y = i + f, i an integer, f in [-1/2, 1/2),
/// 2^f = e^(f ln 2) by its Taylor series to degree 7 (|f ln 2| <= 0.347, the next term
/// < 6e-9), the exponent added into the bits.
#[inline(always)]
#[must_use]
pub fn exp2(y: f32) -> f32 {
    let y = y.clamp(-126.0, 127.0);
    // Round to nearest without `round` (a libm call on baseline x86-64): truncate, then
    // correct by one where the truncation moved by more than 1/2.
    let mut i = y as i32;
    let f0 = y - i as f32;
    i += i32::from(f0 >= 0.5) - i32::from(f0 < -0.5);
    let f = (y - i as f32) * std::f32::consts::LN_2;
    let p = 1.0
        + f * (1.0
            + f * (0.5
                + f * (1.0 / 6.0
                    + f * (1.0 / 24.0
                        + f * (1.0 / 120.0 + f * (1.0 / 720.0 + f * (1.0 / 5040.0)))))));
    f32::from_bits((p.to_bits() as i32 + (i << 23)) as u32)
}

/// x^y for x > 0, y >= 0: exp2(y log2 x); x below the smallest normal f32 is taken as
/// that (the result is then ~0 for any y the kernels use).
#[inline(always)]
#[must_use]
pub fn powf(x: f32, y: f32) -> f32 {
    exp2(y * log2(x.max(f32::MIN_POSITIVE)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powf_is_within_its_bound_of_f64() {
        let mut worst = 0.0f64;
        for k in 0..=20_000u32 {
            // Bases over (0, 2], dense near 1 (the kernel's 1 - mu), exponents 0.5..64.
            let x = (f64::from(k) / 10_000.0).max(1e-6) as f32;
            for y in [0.0f32, 0.5, 0.889, 2.0, 8.0, 12.5, 32.0, 64.0] {
                let want = f64::from(x).powf(f64::from(y));
                if want < f64::from(f32::MIN_POSITIVE) {
                    continue;
                }
                let got = f64::from(powf(x, y));
                let bound = 2e-6 + 2e-7 * (f64::from(y) * f64::from(x).log2()).abs();
                worst = worst.max((got / want - 1.0).abs() / bound);
            }
        }
        // Over the bound nowhere, and within 10x of it somewhere (a bound that could be
        // much smaller would not say what the approximation does).
        assert!(worst <= 1.0, "worst error over its bound: {worst}");
        assert!(
            worst > 0.1,
            "the bound is over 10x the worst error: {worst}"
        );
        // Near 1 from below, where the kernel's base lives.
        for k in 1..1000 {
            let x = 1.0 - k as f32 * 1e-6;
            let want = f64::from(x).powf(8.0);
            assert!((f64::from(powf(x, 8.0)) / want - 1.0).abs() < 2e-6, "x={x}");
        }
    }

    #[test]
    fn exp2_and_log2_hold_their_ranges() {
        assert_eq!(exp2(0.0), 1.0);
        assert_eq!(exp2(-3.0), 0.125);
        assert!((exp2(-200.0) / 2f32.powi(-126) - 1.0).abs() < 1e-6);
        assert_eq!(log2(1.0), 0.0);
        assert!((log2(0.25) + 2.0).abs() < 1e-6);
    }
}

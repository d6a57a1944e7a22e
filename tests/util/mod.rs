//! Shared test helpers: the one approximate-comparison helper and fixtures.
#![allow(dead_code, reason = "each test module uses a subset")]

/// Worst absolute difference between two equally long float slices, with its index.
#[must_use]
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> (f64, usize) {
    assert_eq!(a.len(), b.len(), "compared slices differ in length");
    let mut worst = (0.0f64, 0usize);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).abs();
        if d > worst.0 || d.is_nan() {
            worst = (if d.is_nan() { f64::INFINITY } else { d }, i);
        }
    }
    worst
}

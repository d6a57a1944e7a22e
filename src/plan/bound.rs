//! The error bounds of summing a region of the sphere as one term of the fast path's
//! kernel K(d) = max(cos d, 0) / (a2 + c (1 - cos d))^2 (d the angle from R): from the
//! kernel's derivatives (`error_factors`), relative to the term itself or to its
//! contribution at the lobe's peak, looked up per lobe in an `ErrorTable`. The sparse
//! tree's cut (`plan::sparse`) and the pyramid's certification (`plan::certify`) take
//! their decisions from these, once, for every backend.

use std::f64::consts::FRAC_PI_2;

/// The peak tolerance over the tolerance ([`peak_error`] against [`aggregate_error`]).
pub const PEAK_RATIO: f64 = 1e-3;

/// Margin (radians) of the horizon tests: an f32 direction is within ~1e-7 of its f64.
pub(crate) const HORIZON_MARGIN: f64 = 1e-6;

/// What a bound needs of a region: its luminance-weighted spread and colour shift about
/// the direction it is summed at, and its radius (radians).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cell {
    pub spread: f64,
    pub shift: f64,
    pub radius: f64,
}

/// Bound on the relative error of summing a cell as one term at its luminance-weighted
/// mean direction, for the kernel K(d) = max(cos d, 0) / (a2 + c (1 - cos d))^2 of the
/// angle d from R (`alpha`: GGX's alpha, 1 for the clamped cosine), with R between
/// `near` and `far` from every texel of the cell (`far` < pi/2); `spread` is the cell's
/// largest standard deviation of direction about the mean (radians, luminance-weighted),
/// `shift` the largest angle from the mean to one channel's own weighted mean (a colour
/// gradient across the cell).
///
/// The luminance mean cancels the first-order term of the luminance; a channel keeps
/// `shift` |K'| / K (and its own second-order term). The second-order term is at most
/// spread^2 / 2 (|K_rr| + |K_tt|) / K, with K_rr = K'' along the arc to R and K_tt = K' cot d across it (the Laplacian on the
/// sphere). Both are taken at `near` and at `far`, the larger.
#[must_use]
pub fn aggregate_error(spread: f64, shift: f64, near: f64, far: f64, alpha: f64) -> f64 {
    relative_error(spread, shift, alpha, near.max(0.0))
        .max(relative_error(spread, shift, alpha, far))
}

/// [`aggregate_error`] at one distance `d` (< pi/2).
fn relative_error(spread: f64, shift: f64, alpha: f64, d: f64) -> f64 {
    let (first, second) = error_factors(alpha, d);
    shift * first + 0.5 * (spread * spread + shift * shift) * second
}

/// |K'| / K and (|K_rr| + |K_tt|) / K at distance `d` (< pi/2) ([`aggregate_error`]).
pub(crate) fn error_factors(alpha: f64, d: f64) -> (f64, f64) {
    let a2 = alpha * alpha;
    let c = 0.5 * (1.0 - a2);
    let (sin, cos) = d.sin_cos();
    let t = a2 + c * (1.0 - cos);
    // (ln K)' and (ln K)''; K'' / K = l1^2 + l1'; K' cot d / K = l1 cot d.
    let l1 = -sin / cos - 2.0 * c * sin / t;
    let l1p = -1.0 / (cos * cos) - 2.0 * c * (cos * t - c * sin * sin) / (t * t);
    let across = -1.0 - 2.0 * c * cos / t;
    (l1.abs(), (l1 * l1 + l1p).abs() + across.abs())
}

/// The kernel at angle `d` over its peak, K(d) / K(0) (see [`aggregate_error`]).
#[must_use]
pub fn kernel_over_peak(d: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let t = a2 + 0.5 * (1.0 - a2) * (1.0 - d.cos());
    d.cos().max(0.0) * (a2 / t).powi(2)
}

/// Bound on the error of summing a cell as one term, in units of its contribution at
/// the lobe's peak (K(0) times its radiance x solid angle), with R between `near` and
/// `far` from every texel of the cell, `far` possibly past the horizon: the smooth part
/// ([`aggregate_error`] times the kernel, finite up to the horizon), plus, across the
/// horizon, the kink of max(cos d, 0): the texels above it are at most `radius` above,
/// where K'(pi/2) / K(0) = (a2 / (a2 + c))^2.
#[must_use]
pub fn peak_error(spread: f64, shift: f64, radius: f64, near: f64, far: f64, alpha: f64) -> f64 {
    let top = FRAC_PI_2 - HORIZON_MARGIN;
    let at = |d: f64| relative_error(spread, shift, alpha, d) * kernel_over_peak(d, alpha);
    let smooth = at(near.clamp(0.0, top)).max(at(far.min(top)));
    let kink = if far > top {
        kink_slope(alpha) * radius
    } else {
        0.0
    };
    smooth + kink
}

/// K'(pi/2) / K(0) = (a2 / (a2 + c))^2: the slope of max(cos d, 0) at the horizon over
/// the kernel's peak ([`peak_error`]).
pub(crate) fn kink_slope(alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    (a2 / (a2 + 0.5 * (1.0 - a2))).powi(2)
}

/// [`relative_error`]'s two factors, alone and times [`kernel_over_peak`], for one lobe
/// on a grid of distances from 0 to the horizon, each cell holding the larger value at its two ends
/// (the functions are smooth on the scale of the lobe, the cells 1/4096 of pi/2): what
/// a tile's cut looks up per cell of the tree instead of evaluating them.
pub(crate) struct ErrorTable {
    /// |K'| / K, per cell.
    first: Vec<f64>,
    /// (|K_rr| + |K_tt|) / K, per cell.
    second: Vec<f64>,
    /// The same two times K / K(0) (finite up to the horizon, where |K'| / K is not).
    first_peak: Vec<f64>,
    second_peak: Vec<f64>,
    /// Cells per radian.
    scale: f64,
    /// The kink of max(cos d, 0) at the horizon, K'(pi/2) / K(0).
    kink: f64,
}

impl ErrorTable {
    const CELLS: usize = 4096;

    pub(crate) fn new(alpha: f64) -> Self {
        let top = FRAC_PI_2 - HORIZON_MARGIN;
        let step = top / Self::CELLS as f64;
        let ends: Vec<[f64; 4]> = (0..=Self::CELLS)
            .map(|j| {
                let d = (j as f64 * step).min(top);
                let (first, second) = error_factors(alpha, d);
                let k = kernel_over_peak(d, alpha);
                [first, second, first * k, second * k]
            })
            .collect();
        let cell =
            |i: usize| -> Vec<f64> { ends.windows(2).map(|w| w[0][i].max(w[1][i])).collect() };
        ErrorTable {
            first: cell(0),
            second: cell(1),
            first_peak: cell(2),
            second_peak: cell(3),
            scale: 1.0 / step,
            kink: kink_slope(alpha),
        }
    }

    /// Whether a tile whose (R, l) pairs with the cell `nd` are between `near` and `far`
    /// apart sums its aggregate: [`aggregate_error`] within `tolerance` where the cell is
    /// above the horizon of the whole tile, or [`peak_error`] within `PEAK_RATIO
    /// tolerance`, both bounded from the table.
    ///
    /// `peak_ratio` replaces [`PEAK_RATIO`] where it is smaller: the ratio of the
    /// output's least value to the cell's contribution at the peak, so that a bright
    /// cell at the horizon of a dim texel is held to that texel's value.
    pub(crate) fn takes_aggregate(
        &self,
        cell: Cell,
        near: f64,
        far: f64,
        tolerance: f64,
        peak_ratio: f64,
    ) -> bool {
        let top = FRAC_PI_2 - HORIZON_MARGIN;
        let at = |d: f64| ((d.clamp(0.0, top) * self.scale) as usize).min(Self::CELLS - 1);
        let (jn, jf) = (at(near), at(far));
        // The second-order factor takes the shift's square too (relative_error).
        let q = 0.5 * (cell.spread * cell.spread + cell.shift * cell.shift);
        let rel = |j: usize| cell.shift * self.first[j] + q * self.second[j];
        let (rn, rf) = (rel(jn), rel(jf));
        if far <= top && rn.max(rf) <= tolerance {
            return true;
        }
        let kink = if far > top {
            self.kink * cell.radius
        } else {
            0.0
        };
        let peak = |j: usize| cell.shift * self.first_peak[j] + q * self.second_peak[j];
        peak(jn).max(peak(jf)) + kink <= PEAK_RATIO.min(peak_ratio) * tolerance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sequence::SplitMix64;
    use glam::DVec3;

    /// The exact relative error of summing weighted directions `points` as one term at
    /// their weighted mean direction, for R = `r` (one channel, its own mean: shift 0).
    fn exact(points: &[(DVec3, f64)], r: DVec3, alpha: f64) -> (f64, f64, f64) {
        let k = |p: DVec3| kernel_over_peak(r.dot(p).clamp(-1.0, 1.0).acos(), alpha);
        let w: f64 = points.iter().map(|p| p.1).sum();
        let mean = points.iter().map(|p| p.0 * p.1).sum::<DVec3>().normalize();
        let sum: f64 = points.iter().map(|p| p.1 * k(p.0)).sum();
        let one = w * k(mean);
        let angle = |p: DVec3| r.dot(p).clamp(-1.0, 1.0).acos();
        let near = points.iter().map(|p| angle(p.0)).fold(f64::MAX, f64::min);
        let far = points.iter().map(|p| angle(p.0)).fold(0.0, f64::max);
        ((sum / one - 1.0).abs(), near, far)
    }

    /// The weighted standard deviation of the points' directions about their mean
    /// (radians): the bound's `spread`, as `plan::sparse` measures it.
    fn spread(points: &[(DVec3, f64)]) -> f64 {
        let w: f64 = points.iter().map(|p| p.1).sum();
        let mean = points.iter().map(|p| p.0 * p.1).sum::<DVec3>().normalize();
        let var: f64 = points
            .iter()
            .map(|p| p.1 * mean.dot(p.0).clamp(-1.0, 1.0).acos().powi(2))
            .sum::<f64>()
            / w;
        var.sqrt()
    }

    /// A point `a` radians from `m` towards the unit tangent `t`.
    fn towards(m: DVec3, t: DVec3, a: f64) -> DVec3 {
        m * a.cos() + t * a.sin()
    }

    /// [`aggregate_error`] against the exact kernel, for GGX lobes and the cosine: never
    /// below the exact error where it is small enough to be used (<= 0.1, the largest
    /// tolerance), on seeded random clusters, and within 2x of it on a pair of texels
    /// along the arc to R (so a bound halved fails here).
    #[test]
    fn aggregate_error_bounds_the_exact_kernel_and_is_within_2x() {
        let mut rng = SplitMix64::new(21);
        let mut tightest = 0.0f64;
        let mut checked = 0;
        for alpha in [0.05f64, 0.1, 0.25, 0.5, 1.0] {
            // Radial pairs: two equal texels at d +- s on the great circle through R.
            let r = DVec3::Z;
            for d_frac in [0.5, 1.0, 2.0, 4.0, 8.0] {
                let d = (d_frac * alpha).min(1.2);
                for s_frac in [0.02, 0.05, 0.1] {
                    let s = s_frac * d.max(alpha);
                    let m = towards(r, DVec3::X, d);
                    let t = (DVec3::X * d.cos() - r * d.sin()).normalize();
                    let pts = [(towards(m, t, s), 1.0), (towards(m, t, -s), 1.0)];
                    let (e, near, far) = exact(&pts, r, alpha);
                    let b = aggregate_error(spread(&pts), 0.0, near, far, alpha);
                    if b <= 0.1 {
                        assert!(e <= b, "alpha {alpha} d {d} s {s}: exact {e} > bound {b}");
                        tightest = tightest.max(e / b);
                        checked += 1;
                    }
                }
            }
            // Random clusters of 2-12 texels of random weight within a cap around m.
            for _ in 0..400 {
                let d = rng.next_f64() * 1.4;
                let m = towards(r, DVec3::X, d);
                let (t1, t2) = ((DVec3::X * d.cos() - r * d.sin()).normalize(), DVec3::Y);
                let cap = (0.02 + 0.2 * rng.next_f64()) * d.max(alpha);
                let n = 2 + (rng.next_u64() % 11) as usize;
                let pts: Vec<(DVec3, f64)> = (0..n)
                    .map(|_| {
                        let (a, phi) = (
                            cap * rng.next_f64().sqrt(),
                            std::f64::consts::TAU * rng.next_f64(),
                        );
                        let dir = (t1 * phi.cos() + t2 * phi.sin()).normalize();
                        (towards(m, dir, a), 0.1 + rng.next_f64())
                    })
                    .collect();
                let (e, near, far) = exact(&pts, r, alpha);
                if far >= FRAC_PI_2 - HORIZON_MARGIN {
                    continue;
                }
                let b = aggregate_error(spread(&pts), 0.0, near, far, alpha);
                if b <= 0.1 {
                    assert!(
                        e <= b,
                        "alpha {alpha} cluster at {d}: exact {e} > bound {b}"
                    );
                    checked += 1;
                }
            }
        }
        eprintln!("aggregate_error: {checked} cells, tightest exact / bound {tightest:.3}");
        assert!(
            checked > 500,
            "too few cells in the bound's range: {checked}"
        );
        assert!(
            tightest > 0.5,
            "the bound is over 2x the exact error everywhere ({tightest}): it could be halved"
        );
    }
}

//! The error bounds of summing a region of the sphere as one term of a lobe K(d) of the
//! angle d from R ([`Lobe`]: the fast path's GGX kernel, or the Charlie cube's): from the
//! kernel's derivatives (`error_factors`), relative to the term itself or to its
//! contribution at the lobe's peak, looked up per lobe in an `ErrorTable`. The sparse
//! tree's cut (`plan::sparse`) and the pyramid's certification (`plan::certify`) take
//! their decisions from these, once, for every backend.

use std::f64::consts::{FRAC_PI_2, PI};

/// The peak tolerance over the tolerance ([`peak_error`] against [`aggregate_error`]).
pub const PEAK_RATIO: f64 = 1e-3;

/// Margin (radians) of the horizon tests: an f32 direction is within ~1e-7 of its f64.
pub(crate) const HORIZON_MARGIN: f64 = 1e-6;

/// A kernel of the angle d from R that the bounds hold, both zero past the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lobe {
    /// The fast path's K(d) = max(cos d, 0) / (a2 + c (1 - cos d))^2, a2 = alpha^2 (<= 1),
    /// c = (1 - a2) / 2, of GGX's alpha (1: the irradiance's clamped cosine); peak at d = 0.
    Ggx(f64),
    /// The Charlie cube's K(d) = max(cos d, 0) (1 - cos d)^h of its exponent h = half_k
    /// (`plan::charlie::CharlieLevel::half_k`, > 0); peak at cos d = 1 / (1 + h).
    Charlie(f64),
}

impl Lobe {
    /// A Charlie lobe's K at its peak, cos d = 1 / (1 + h).
    fn charlie_peak(h: f64) -> f64 {
        (1.0 / (1.0 + h)) * (h / (1.0 + h)).powf(h)
    }

    /// The peak over the kernel's integral over the sphere (1/sr): a term's contribution
    /// at the peak per unit of its luminance x solid angle, where the sparse set is
    /// added to the numerator over that integral.
    pub(crate) fn peak_gain(self) -> f64 {
        match self {
            Lobe::Ggx(alpha) => {
                let a2 = (alpha * alpha).min(1.0);
                1.0 / (a2 * a2 * crate::math::brdf::ggx_kernel_integral(a2))
            }
            // 2 pi Integral_0^1 mu (1 - mu)^h dmu = 2 pi / ((h + 1)(h + 2)).
            Lobe::Charlie(h) => Lobe::charlie_peak(h) * (h + 1.0) * (h + 2.0) / (2.0 * PI),
        }
    }
}

/// What a bound needs of a region: its luminance-weighted spread and colour shift about
/// the direction it is summed at, and its radius (radians).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cell {
    pub spread: f64,
    pub shift: f64,
    pub radius: f64,
}

/// Bound on the relative error of summing a cell as one term at its luminance-weighted
/// mean direction, for the kernel `lobe` of the angle d from R, with R between `near`
/// and `far` from every texel of the cell (`far` < pi/2); `spread` is the cell's largest
/// standard deviation of direction about the mean (radians, luminance-weighted), `shift`
/// the largest angle from the mean to one channel's own weighted mean (a colour gradient
/// across the cell).
///
/// The luminance mean cancels the first-order term of the luminance; a channel keeps
/// `shift` |K'| / K (and its own second-order term). The second-order term is at most
/// spread^2 / 2 (|K_rr| + |K_tt|) / K, with K_rr = K'' along the arc to R and K_tt = K'
/// cot d across it (the Laplacian on the sphere). Both are taken at their largest over
/// [near, far]: at the ends and at [`INTERIOR`] points between (the Charlie lobe's
/// factors are not monotone in d: |K'| / K vanishes at its peak).
///
/// Both are Taylor terms about the mean: exact to second order where K is smooth on the
/// cell's scale. A Charlie lobe is not, inside its cap: (ln K)' ~ 2 h / d there, so
/// K''(x) at a texel `radius` from the mean is up to exp(|ln K'| radius) times K''
/// there relative to K at the mean (the remainder's Lagrange form), and the second-order
/// term is multiplied by that growth ([`growth`]; 1 for GGX lobes, whose (ln K)' stays
/// small on the cells the cut takes: their test holds without it).
#[must_use]
pub fn aggregate_error(
    spread: f64,
    shift: f64,
    radius: f64,
    near: f64,
    far: f64,
    lobe: Lobe,
) -> f64 {
    let g = growth(lobe, near, far, radius);
    over(near.max(0.0), far, |d| {
        relative_error(spread, shift, lobe, d, g)
    })
}

/// The second-order term's growth across a cell of `radius` ([`aggregate_error`]):
/// exp(largest |K'| / K over [near, far] x radius) for a Charlie lobe, 1 for GGX.
#[must_use]
pub fn growth(lobe: Lobe, near: f64, far: f64, radius: f64) -> f64 {
    match lobe {
        Lobe::Ggx(_) => 1.0,
        Lobe::Charlie(_) => {
            let top = FRAC_PI_2 - HORIZON_MARGIN;
            let first = over(near.max(0.0).min(top), far.min(top), |d| {
                error_factors(lobe, d.max(1e-9)).0
            });
            growth_of(first, radius)
        }
    }
}

/// exp(first x radius), capped (a growth past e^30 takes no aggregate anyway).
fn growth_of(first: f64, radius: f64) -> f64 {
    (first * radius).min(30.0).exp()
}

/// Points between `near` and `far` at which [`aggregate_error`] and [`peak_error`] are
/// also taken.
pub const INTERIOR: usize = 32;

/// The largest of `f` at `lo`, `hi` and [`INTERIOR`] points evenly between.
fn over(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    (0..=INTERIOR + 1)
        .map(|k| lo + (hi - lo) * k as f64 / (INTERIOR + 1) as f64)
        .map(f)
        .fold(0.0, f64::max)
}

/// [`aggregate_error`] at one distance `d` (< pi/2).
fn relative_error(spread: f64, shift: f64, lobe: Lobe, d: f64, growth: f64) -> f64 {
    let (first, second) = error_factors(lobe, d);
    shift * first + 0.5 * (spread * spread + shift * shift) * second * growth
}

/// |K'| / K and (|K_rr| + |K_tt|) / K at distance `d` (< pi/2) ([`aggregate_error`]),
/// from (ln K)' = l1 and its derivative: K'' / K = l1^2 + l1', K' cot d / K = l1 cot d.
pub(crate) fn error_factors(lobe: Lobe, d: f64) -> (f64, f64) {
    let (sin, cos) = d.sin_cos();
    // (l1, l1', l1 cot d).
    let (l1, l1p, across) = match lobe {
        Lobe::Ggx(alpha) => {
            let a2 = alpha * alpha;
            let c = 0.5 * (1.0 - a2);
            let t = a2 + c * (1.0 - cos);
            (
                -sin / cos - 2.0 * c * sin / t,
                -1.0 / (cos * cos) - 2.0 * c * (cos * t - c * sin * sin) / (t * t),
                -1.0 - 2.0 * c * cos / t,
            )
        }
        Lobe::Charlie(h) => {
            // ln K = ln cos d + h ln(1 - cos d); 1 - cos d as 2 sin^2(d / 2) (exact near
            // 0, where l1 ~ 2 h / d: at d = 0 the factors are infinite, never NaN).
            let u = 2.0 * (0.5 * d).sin().powi(2);
            (
                -sin / cos + h * sin / u,
                -1.0 / (cos * cos) - h / u,
                -1.0 + h * cos / u,
            )
        }
    };
    (l1.abs(), (l1 * l1 + l1p).abs() + across.abs())
}

/// The kernel at angle `d` over its peak, K(d) / K(peak) (see [`aggregate_error`]).
#[must_use]
pub fn kernel_over_peak(d: f64, lobe: Lobe) -> f64 {
    match lobe {
        Lobe::Ggx(alpha) => {
            let a2 = alpha * alpha;
            let t = a2 + 0.5 * (1.0 - a2) * (1.0 - d.cos());
            d.cos().max(0.0) * (a2 / t).powi(2)
        }
        Lobe::Charlie(_) if d >= FRAC_PI_2 => 0.0,
        // 1 - cos d as 2 sin^2(d / 2), exact near 0.
        Lobe::Charlie(h) => {
            d.cos() * (2.0 * (0.5 * d).sin().powi(2)).powf(h) / Lobe::charlie_peak(h)
        }
    }
}

/// Bound on the error of summing a cell as one term, in units of its contribution at
/// the lobe's peak (K(peak) times its radiance x solid angle), with R between `near` and
/// `far` from every texel of the cell, `far` possibly past the horizon: the smooth part
/// ([`aggregate_error`] times the kernel, finite up to the horizon), plus, across the
/// horizon, the kink of max(cos d, 0): the texels above it are at most `radius` above,
/// where the kernel's slope is `kink_slope`.
#[must_use]
pub fn peak_error(spread: f64, shift: f64, radius: f64, near: f64, far: f64, lobe: Lobe) -> f64 {
    let top = FRAC_PI_2 - HORIZON_MARGIN;
    let g = growth(lobe, near, far, radius);
    let at = |d: f64| relative_error(spread, shift, lobe, d, g) * kernel_over_peak(d, lobe);
    let smooth = over(near.clamp(0.0, top), far.min(top), |d| {
        // At d = 0 a Charlie lobe's factors are infinite and its kernel 0: the limit 0.
        if kernel_over_peak(d, lobe) == 0.0 {
            0.0
        } else {
            at(d)
        }
    });
    let kink = if far > top {
        kink_slope(lobe) * radius
    } else {
        0.0
    };
    smooth + kink
}

/// |K'(pi/2)| / K(peak): the slope of max(cos d, 0) at the horizon over the kernel's
/// peak ([`peak_error`]): (a2 / (a2 + c))^2 for GGX, 1 / K(peak) for Charlie (whose
/// (1 - cos d)^h is 1 there).
pub(crate) fn kink_slope(lobe: Lobe) -> f64 {
    match lobe {
        Lobe::Ggx(alpha) => {
            let a2 = alpha * alpha;
            (a2 / (a2 + 0.5 * (1.0 - a2))).powi(2)
        }
        Lobe::Charlie(h) => 1.0 / Lobe::charlie_peak(h),
    }
}

/// [`relative_error`]'s two factors, alone and times [`kernel_over_peak`], for one lobe
/// on a grid of distances from 0 to the horizon, each cell holding the larger value at
/// its two ends (the functions are smooth on the scale of the lobe, the cells 1/4096 of
/// pi/2), and the largest over any range of cells (a sparse table of maxima): what a
/// tile's cut looks up per cell of the tree instead of evaluating them.
pub(crate) struct ErrorTable {
    /// Per factor (|K'| / K, (|K_rr| + |K_tt|) / K, and the same two times K / K(peak),
    /// finite up to the horizon, where |K'| / K is not), per power of two 2^p, the
    /// largest over cells i..i + 2^p.
    maxima: [Vec<Vec<f64>>; 4],
    /// Cells per radian.
    scale: f64,
    /// The kink of max(cos d, 0) at the horizon over the peak ([`kink_slope`]).
    kink: f64,
    /// Whether the second-order term grows across a cell ([`growth`]: Charlie lobes).
    grows: bool,
}

impl ErrorTable {
    const CELLS: usize = 4096;

    pub(crate) fn new(lobe: Lobe) -> Self {
        let top = FRAC_PI_2 - HORIZON_MARGIN;
        let step = top / Self::CELLS as f64;
        let ends: Vec<[f64; 4]> = (0..=Self::CELLS)
            .map(|j| {
                let d = (j as f64 * step).min(top);
                let (first, second) = error_factors(lobe, d);
                let k = kernel_over_peak(d, lobe);
                // Where the kernel is 0 (a Charlie lobe at d = 0) its share is 0.
                let peak = |f: f64| if k == 0.0 { 0.0 } else { f * k };
                [first, second, peak(first), peak(second)]
            })
            .collect();
        let maxima = std::array::from_fn(|i| {
            let mut levels: Vec<Vec<f64>> =
                vec![ends.windows(2).map(|w| w[0][i].max(w[1][i])).collect()];
            let mut span = 1;
            while 2 * span <= Self::CELLS {
                let prev = &levels[levels.len() - 1];
                let next = (0..=Self::CELLS - 2 * span)
                    .map(|k| prev[k].max(prev[k + span]))
                    .collect();
                levels.push(next);
                span *= 2;
            }
            levels
        });
        ErrorTable {
            maxima,
            scale: 1.0 / step,
            kink: kink_slope(lobe),
            grows: matches!(lobe, Lobe::Charlie(_)),
        }
    }

    /// The largest of factor `i` over cells `lo..=hi`.
    fn max(&self, i: usize, lo: usize, hi: usize) -> f64 {
        let p = (usize::BITS - 1 - (hi - lo + 1).leading_zeros()) as usize;
        let level = &self.maxima[i][p];
        level[lo].max(level[hi + 1 - (1 << p)])
    }

    /// Whether a tile whose (R, l) pairs with the cell `nd` are between `near` and `far`
    /// apart sums its aggregate: [`aggregate_error`] within `tolerance` where the cell is
    /// above the horizon of the whole tile, or [`peak_error`] within `PEAK_RATIO
    /// tolerance`, both bounded from the table (each factor at its largest over the
    /// cells from `near` to `far`).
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
        let first = self.max(0, jn, jf);
        let mut q = 0.5 * (cell.spread * cell.spread + cell.shift * cell.shift);
        if self.grows {
            q *= growth_of(first, cell.radius);
        }
        if far <= top && cell.shift * first + q * self.max(1, jn, jf) <= tolerance {
            return true;
        }
        let kink = if far > top {
            self.kink * cell.radius
        } else {
            0.0
        };
        cell.shift * self.max(2, jn, jf) + q * self.max(3, jn, jf) + kink
            <= PEAK_RATIO.min(peak_ratio) * tolerance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sequence::SplitMix64;
    use glam::DVec3;

    /// The exact relative error of summing weighted directions `points` as one term at
    /// their weighted mean direction, for R = `r` (one channel, its own mean: shift 0).
    fn exact(points: &[(DVec3, f64)], r: DVec3, lobe: Lobe) -> (f64, f64, f64) {
        let k = |p: DVec3| kernel_over_peak(r.dot(p).clamp(-1.0, 1.0).acos(), lobe);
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

    /// The largest angle from the points' weighted mean direction to one of them.
    fn radius(points: &[(DVec3, f64)]) -> f64 {
        let mean = points.iter().map(|p| p.0 * p.1).sum::<DVec3>().normalize();
        points
            .iter()
            .map(|p| mean.dot(p.0).clamp(-1.0, 1.0).acos())
            .fold(0.0, f64::max)
    }

    /// 2-12 texels of random weight uniform within a cap of radius `cap` about the
    /// direction `d` radians from `r` towards +X.
    fn cluster(rng: &mut SplitMix64, r: DVec3, d: f64, cap: f64) -> Vec<(DVec3, f64)> {
        let m = towards(r, DVec3::X, d);
        let (t1, t2) = ((DVec3::X * d.cos() - r * d.sin()).normalize(), DVec3::Y);
        let n = 2 + (rng.next_u64() % 11) as usize;
        (0..n)
            .map(|_| {
                let (a, phi) = (
                    cap * rng.next_f64().sqrt(),
                    std::f64::consts::TAU * rng.next_f64(),
                );
                let dir = (t1 * phi.cos() + t2 * phi.sin()).normalize();
                (towards(m, dir, a), 0.1 + rng.next_f64())
            })
            .collect()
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
                    let (e, near, far) = exact(&pts, r, Lobe::Ggx(alpha));
                    let b = aggregate_error(
                        spread(&pts),
                        0.0,
                        radius(&pts),
                        near,
                        far,
                        Lobe::Ggx(alpha),
                    );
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
                let cap = (0.02 + 0.2 * rng.next_f64()) * d.max(alpha);
                let pts = cluster(&mut rng, r, d, cap);
                let (e, near, far) = exact(&pts, r, Lobe::Ggx(alpha));
                if far >= FRAC_PI_2 - HORIZON_MARGIN {
                    continue;
                }
                let b =
                    aggregate_error(spread(&pts), 0.0, radius(&pts), near, far, Lobe::Ggx(alpha));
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

    /// The same for the Charlie mips' lobes (h from mip 1 at face 512 to the roughest):
    /// [`aggregate_error`] never below the exact error where it is <= 5 %, on radial
    /// pairs about the ring-shaped peak and on seeded random clusters from the cap to
    /// the horizon, and within 2x of it somewhere (a bound halved fails); and
    /// [`peak_error`] never below the exact error in units of the peak, the kink across
    /// the horizon included.
    #[test]
    fn charlie_bounds_hold_for_the_exact_kernel_and_are_within_2x() {
        // The bounds are second order: held where they are small enough to be used
        // (the largest cluster tolerance is 0.2 x draft's 2 %; at 10 % the third order
        // shows, 0.0977 against 0.0974 for h 12.5 in the cap).
        const LIMIT: f64 = 0.05;
        let mut rng = SplitMix64::new(31);
        let (mut tightest, mut checked, mut peaks) = (0.0f64, 0, 0);
        let r = DVec3::Z;
        for h in [1.39f64, 3.125, 8.0, 12.5, 50.0] {
            let lobe = Lobe::Charlie(h);
            let peak_d = (1.0 / (1.0 + h)).acos();
            // Radial pairs about distances from the cap to just inside the horizon.
            for d in [0.3, 0.6, 0.9, peak_d - 0.1, peak_d, peak_d + 0.03, 1.5] {
                for s in [0.002, 0.005, 0.01, 0.03] {
                    let m = towards(r, DVec3::X, d);
                    let t = (DVec3::X * d.cos() - r * d.sin()).normalize();
                    let pts = [(towards(m, t, s), 1.0), (towards(m, t, -s), 1.0)];
                    let (e, near, far) = exact(&pts, r, lobe);
                    if far >= FRAC_PI_2 - HORIZON_MARGIN {
                        continue;
                    }
                    let b = aggregate_error(spread(&pts), 0.0, radius(&pts), near, far, lobe);
                    if b <= LIMIT {
                        assert!(e <= b, "h {h} d {d} s {s}: exact {e} > bound {b}");
                        tightest = tightest.max(e / b);
                        checked += 1;
                    }
                }
            }
            // Random clusters, some straddling the horizon (held by peak_error alone).
            for k in 0..500 {
                // Every fifth about the horizon.
                let d = if k % 5 == 0 {
                    FRAC_PI_2 - 0.02 + 0.03 * rng.next_f64()
                } else {
                    0.1 + rng.next_f64() * 1.5
                };
                let cap = 0.001 + 0.03 * rng.next_f64();
                let pts = cluster(&mut rng, r, d, cap);
                let (e, near, far) = exact(&pts, r, lobe);
                // The exact error in units of the peak: |sum - one| / (w K(peak)).
                let mean = pts.iter().map(|p| p.0 * p.1).sum::<DVec3>().normalize();
                let one = kernel_over_peak(r.dot(mean).clamp(-1.0, 1.0).acos(), lobe);
                let e_peak = e * one;
                let bp = peak_error(spread(&pts), 0.0, radius(&pts), near, far, lobe);
                if far < FRAC_PI_2 - HORIZON_MARGIN {
                    let b = aggregate_error(spread(&pts), 0.0, radius(&pts), near, far, lobe);
                    if b <= LIMIT {
                        assert!(e <= b, "h {h} cluster at {d}: exact {e} > bound {b}");
                        checked += 1;
                    }
                } else if one > 0.0 {
                    // Across the horizon `one` may be 0 (the mean below it); skip those.
                    assert!(
                        e_peak <= bp,
                        "h {h} cluster at {d} across the horizon: exact {e_peak} > {bp}"
                    );
                    peaks += 1;
                }
                if bp <= LIMIT && far < FRAC_PI_2 - HORIZON_MARGIN {
                    assert!(e_peak <= bp, "h {h} at {d}: peak exact {e_peak} > {bp}");
                }
            }
        }
        eprintln!("charlie: {checked} cells, {peaks} across the horizon, tightest {tightest:.3}");
        assert!(
            checked > 500 && peaks > 20,
            "too few cells: {checked}, {peaks}"
        );
        assert!(
            tightest > 0.5,
            "the bound is over 2x the exact error everywhere ({tightest}): it could be halved"
        );
    }
}

//! A texel (or a part of one) as one weighted point sample, and what that costs: its
//! exact solid angle, its centroid (the normalised mean of its unit directions) and its
//! second moment about the centroid, with the midpoint rule's bound on a kernel of known
//! curvature.
//!
//! Why the centroid: a texel's integral of a smooth kernel K, taken as K at one point
//! times the solid angle, errs to first order by grad K . (centroid - point). At the
//! (phi, theta) centre of an equirect texel that offset is Delta theta / 6 in the polar
//! row (Delta theta^2 cot(theta) / 12 elsewhere), enough to put a narrow lobe off by
//! percents at a sun near a pole. At the centroid the first order vanishes, and what is
//! left is bounded by half the kernel's curvature times the second moment
//! ([`midpoint_bound`]).

use crate::math::direction::{equirect_direction, CubeFace};
use crate::math::solid_angle::{cube_rect_solid_angle, equirect_texel_solid_angle};
use glam::DVec3;
use std::f64::consts::PI;

/// A cell of the sphere as one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// Unit centroid direction.
    pub dir: DVec3,
    /// Exact solid angle (sr).
    pub omega: f64,
    /// Mean squared chord distance from the centroid (sr-weighted), 2 (1 - |mean|).
    pub m2: f64,
    /// Largest chord distance from the centroid to a corner of the cell.
    pub reach: f64,
}

/// The 4-point Gauss-Legendre rule on [-1, 1] (exact to degree 7; over a texel-sized
/// cell its error on these smooth moments is far below f64's use here).
const GL4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_8),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_8),
];

/// The centroid, second moment and reach of the cell [x0, x1] x [y0, y1] of a chart
/// `point(x, y) -> (unit direction, area density)`, with `omega` its exact solid angle
/// and `corners` its corner directions. The moments are taken by 4 x 4 Gauss-Legendre
/// points, the second about the centroid directly (no cancellation of 1 - |mean|).
fn moments(
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    omega: f64,
    corners: [DVec3; 4],
    point: impl Fn(f64, f64) -> (DVec3, f64),
) -> Cell {
    let (xm, xh, ym, yh) = (
        0.5 * (x0 + x1),
        0.5 * (x1 - x0),
        0.5 * (y0 + y1),
        0.5 * (y1 - y0),
    );
    let mut samples = [(DVec3::ZERO, 0.0); 16];
    for (k, s) in samples.iter_mut().enumerate() {
        let ((a, wa), (b, wb)) = (GL4[k % 4], GL4[k / 4]);
        let (d, density) = point(xm + xh * a, ym + yh * b);
        *s = (d, wa * wb * density);
    }
    let mean: DVec3 = samples.iter().map(|&(d, w)| d * w).sum();
    let dir = mean.try_normalize().unwrap_or(corners[0]);
    let total: f64 = samples.iter().map(|s| s.1).sum();
    let m2 = samples
        .iter()
        .map(|&(d, w)| w * (d - dir).length_squared())
        .sum::<f64>()
        / total.max(f64::MIN_POSITIVE);
    let reach = corners
        .iter()
        .map(|c| (*c - dir).length())
        .fold(0.0, f64::max);
    Cell {
        dir,
        omega,
        m2,
        reach,
    }
}

/// Part (`a`, `b`) of an `s` x `s` split of equirect texel (`x`, `y`) of a `w` x `h`
/// probe (split evenly in u and v).
#[must_use]
pub fn equirect_cell(x: u32, y: u32, w: u32, h: u32, s: u32, a: u32, b: u32) -> Cell {
    let (ws, hs) = (w * s, h * s);
    let (xs, ys) = (x * s + a, y * s + b);
    let u = |i: u32| f64::from(i) / f64::from(ws);
    let v = |j: u32| f64::from(j) / f64::from(hs);
    let (u0, u1, v0, v1) = (u(xs), u(xs + 1), v(ys), v(ys + 1));
    let corners = [
        equirect_direction(u0, v0),
        equirect_direction(u1, v0),
        equirect_direction(u0, v1),
        equirect_direction(u1, v1),
    ];
    // Area density in (u, v): 2 pi sin(theta) x pi.
    moments(
        (u0, u1, v0, v1),
        equirect_texel_solid_angle(ys, ws, hs),
        corners,
        |u, v| (equirect_direction(u, v), 2.0 * PI * PI * (PI * v).sin()),
    )
}

/// One row of the parts of an `s` x `s` split of an equirect texel: every part in it
/// has this centroid v (its u is its own centre, by symmetry), solid angle and spread.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartRow {
    /// Centroid's v (= theta / pi).
    pub v: f64,
    /// Solid angle of each part (sr).
    pub omega: f64,
    /// Each part's [`Cell::m2`].
    pub m2: f64,
}

/// The `s` part rows of an `s` x `s` split of the texels of row `y` of a `w` x `h` probe.
#[must_use]
pub fn equirect_part_rows(y: u32, w: u32, h: u32, s: u32) -> Vec<PartRow> {
    (0..s)
        .map(|b| {
            let cell = equirect_cell(0, y, w, h, s, 0, b);
            let d = cell.dir;
            PartRow {
                v: d.x.hypot(d.z).atan2(d.y) / PI,
                omega: equirect_texel_solid_angle(y * s + b, w * s, h * s),
                m2: cell.m2,
            }
        })
        .collect()
}

/// The parts of texel `x` of a split whose part rows are `rows`: (direction, solid
/// angle, spread) each.
pub fn equirect_parts(
    x: u32,
    w: u32,
    rows: &[PartRow],
) -> impl Iterator<Item = (DVec3, f64, f64)> + '_ {
    let s = rows.len() as u32;
    rows.iter().flat_map(move |p| {
        (0..s).map(move |a| {
            let u = (f64::from(x * s + a) + 0.5) / f64::from(w * s);
            (equirect_direction(u, p.v), p.omega, p.m2)
        })
    })
}

/// Part (`a`, `b`) of an `s` x `s` split of texel (`i`, `j`) of a face of `n`.
#[must_use]
pub fn cube_cell(face: CubeFace, i: u32, j: u32, n: u32, s: u32, a: u32, b: u32) -> Cell {
    let ns = f64::from(n * s);
    let c = |k: u32| 2.0 * f64::from(k) / ns - 1.0;
    let (a0, a1, b0, b1) = (
        c(i * s + a),
        c(i * s + a + 1),
        c(j * s + b),
        c(j * s + b + 1),
    );
    let dir = |p: f64, q: f64| face.direction(p, q).normalize();
    let corners = [dir(a0, b0), dir(a1, b0), dir(a0, b1), dir(a1, b1)];
    moments(
        (a0, a1, b0, b1),
        cube_rect_solid_angle(a0, a1, b0, b1),
        corners,
        |p, q| (dir(p, q), (1.0 + p * p + q * q).powf(-1.5)),
    )
}

/// Bounds on a kernel's variation, relative to its own value, where the bound is
/// taken: `curvature`, the largest |eigenvalue| of its Hessian on the sphere over K
/// (1/sr), and `slope`, the largest |gradient| over K (1/rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curvature {
    /// sup |Hess K| / K.
    pub curvature: f64,
    /// sup |grad K| / K.
    pub slope: f64,
}

/// The lowest R.l the GGX curvature bound is taken over: the kernel's factor max(R.l, 0)
/// has a kink at the horizon, where no relative bound holds; above R.l = 0.1 (84 deg)
/// it is, and below it a lobe narrow enough to need the bound has fallen below
/// (alpha^2 / 0.45)^2 of its peak.
pub const GGX_MIN_COSINE: f64 = 0.1;

/// [`Curvature`] of the contract's GGX kernel K(l) = D(h) max(R.l, 0) (n = v = R) of
/// `alpha`, over R.l in [[`GGX_MIN_COSINE`], 1]. K is radial about R: with mu = cos t,
/// k(mu) = mu / s^2, s = a2 + c (1 - mu), c = (1 - a2) / 2, its Hessian's eigenvalues
/// are K'' (along t) and K' cot t (across), K' = -sin t k', K'' = -mu k' + sin^2 t k'',
/// k'/k = 1/mu + 2c/s, k''/k = 4c/(mu s) + 6c^2/s^2. Taken on a geometric grid of t
/// from 1e-7 rad (fine enough to see a lobe of alpha 1e-3) and at t = 0 (1/alpha^2).
#[must_use]
pub fn ggx_curvature(alpha: f64) -> Curvature {
    let a2 = (alpha * alpha).clamp(1e-12, 1.0);
    let c = 0.5 * (1.0 - a2);
    let t_max = GGX_MIN_COSINE.acos();
    let (t_min, steps) = (1e-7f64, 4000);
    let mut out = Curvature {
        curvature: 1.0 / a2,
        slope: 0.0,
    };
    for k in 0..=steps {
        let t = t_min * (t_max / t_min).powf(f64::from(k) / f64::from(steps));
        let (st, mu) = t.sin_cos();
        let s = a2 + c * (1.0 - mu);
        let d1 = 1.0 / mu + 2.0 * c / s;
        let d2 = 4.0 * c / (mu * s) + 6.0 * c * c / (s * s);
        let along = (-mu * d1 + st * st * d2).abs();
        let across = mu * d1;
        out.curvature = out.curvature.max(along).max(across);
        out.slope = out.slope.max(st * d1);
    }
    out
}

/// The midpoint rule's relative error on `cell` for a kernel of `k`'s curvature:
/// |Integral K - omega K(centroid)| <= (1/2) sup|Hess K| omega m2 (the first order
/// vanishes at the centroid), with sup|Hess K| <= curvature K(centroid) exp(slope
/// reach) over the cell; the last factor covers the geodesic's excess over the chord
/// (1 + reach^2 / 12) and the third-order rest of the first moment.
#[must_use]
pub fn midpoint_bound(cell: &Cell, k: &Curvature) -> f64 {
    0.5 * k.curvature * cell.m2 * (k.slope * cell.reach).exp() * (1.0 + cell.reach * cell.reach)
}

/// The split of a cell into `s` x `s` parts that holds [`midpoint_bound`] to
/// `tolerance` on every part: the fewest `s` up to `max`, from `part(s, a, b)` (the
/// parts of each split). The bound falls about as 1/s^2, so the first guess is taken
/// from the whole cell's and moved until the parts say it is the fewest.
pub fn split_for(
    tolerance: f64,
    max: u32,
    k: &Curvature,
    part: impl Fn(u32, u32, u32) -> Cell,
) -> u32 {
    if tolerance <= 0.0 || !tolerance.is_finite() {
        return 1;
    }
    let max = max.max(1);
    let worst = |s: u32| {
        (0..s * s)
            .map(|p| midpoint_bound(&part(s, p % s, p / s), k))
            .fold(0.0, f64::max)
    };
    let whole = midpoint_bound(&part(1, 0, 0), k);
    let mut s = ((whole / tolerance).sqrt().ceil() as u32).clamp(1, max);
    while s > 1 && worst(s - 1) <= tolerance {
        s -= 1;
    }
    while s < max && worst(s) > tolerance {
        s += 1;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::direction::{cube_texel_direction, equirect_texel_direction};
    use crate::math::quadrature::GaussLegendre;
    use crate::math::solid_angle::cube_texel_solid_angle;

    /// The kernel of [`ggx_curvature`], up to its constant.
    fn kernel(r: DVec3, l: DVec3, a2: f64) -> f64 {
        let mu = r.dot(l);
        if mu <= 0.0 {
            return 0.0;
        }
        let s = a2 + 0.5 * (1.0 - mu) * (1.0 - a2);
        mu / (s * s)
    }

    /// A cell's integral of the kernel by 40 x 40 Gauss-Legendre points in (u, v).
    fn equirect_integral(x: u32, y: u32, w: u32, h: u32, r: DVec3, a2: f64) -> f64 {
        let gl = GaussLegendre::new(40);
        let (u0, u1) = (f64::from(x) / f64::from(w), f64::from(x + 1) / f64::from(w));
        let (v0, v1) = (f64::from(y) / f64::from(h), f64::from(y + 1) / f64::from(h));
        let mut sum = 0.0;
        for (v, wv) in gl.points(v0, v1) {
            for (u, wu) in gl.points(u0, u1) {
                let density = 2.0 * PI * PI * (PI * v).sin();
                sum += wu * wv * density * kernel(r, equirect_direction(u, v), a2);
            }
        }
        sum
    }

    #[test]
    fn cells_have_the_exact_solid_angle_and_split_into_their_texel() {
        let (w, h) = (64, 32);
        for y in [0, 1, 7, 16, 31] {
            let whole = equirect_cell(5, y, w, h, 1, 0, 0);
            assert!((whole.omega / equirect_texel_solid_angle(y, w, h) - 1.0).abs() < 1e-12);
            let parts: f64 = (0..9)
                .map(|p| equirect_cell(5, y, w, h, 3, p % 3, p / 3).omega)
                .sum();
            assert!((parts / whole.omega - 1.0).abs() < 1e-12);
            // Away from the poles the centroid is the centre to second order; in the
            // polar row it sits a sixth of a row further from the pole.
            let centre = equirect_texel_direction(5, y, w, h);
            let off = whole.dir.angle_between(centre);
            let dt = PI / f64::from(h);
            if y == 0 || y == h - 1 {
                assert!((off / (dt / 6.0) - 1.0).abs() < 0.01, "{off}");
            } else {
                assert!(off < dt * dt, "{y} {off}");
            }
        }
        let n = 8;
        for face in CubeFace::ALL {
            let c = cube_cell(face, 2, 6, n, 1, 0, 0);
            assert!((c.omega / cube_texel_solid_angle(2, 6, n) - 1.0).abs() < 1e-12);
            assert!(c.dir.angle_between(cube_texel_direction(face, 2, 6, n)) < 0.01);
        }
    }

    /// The bound holds against the kernel's integral over cells of every row of a coarse
    /// probe (the polar rows included), for lobes of alpha 0.01 to 1 centred on, beside
    /// and several lobes from the cell; and it is tight enough that half of it fails.
    #[test]
    fn the_midpoint_bound_holds_for_the_kernel() {
        let (w, h) = (512, 256);
        let mut tightest = 0.0f64;
        for alpha in [0.01, 0.03, 0.0625, 0.15, 0.4, 1.0] {
            let k = ggx_curvature(alpha);
            let a2 = alpha * alpha;
            for y in [0, 1, 2, 40, 128, 255] {
                for s in [1, 2, 4] {
                    for (a, b) in [(0, 0), (s - 1, s - 1)] {
                        let cell = equirect_cell(100, y, w, h, s, a, b);
                        let bound = midpoint_bound(&cell, &k);
                        let t0 = cell.dir;
                        let side = t0.cross(DVec3::Y).try_normalize().unwrap_or(DVec3::X);
                        for offset in [0.0, 0.3, 1.0, 2.0, 5.0] {
                            let angle = offset * alpha.max(cell.reach);
                            let r = (t0 * angle.cos() + side * angle.sin()).normalize();
                            if r.dot(t0) < GGX_MIN_COSINE + cell.reach {
                                continue;
                            }
                            let exact = {
                                let (ws, hs) = (w * s, h * s);
                                equirect_integral(100 * s + a, y * s + b, ws, hs, r, a2)
                            };
                            let point = cell.omega * kernel(r, cell.dir, a2);
                            let err = (exact - point).abs() / point;
                            assert!(
                                err <= bound,
                                "alpha {alpha} row {y} s {s} offset {offset}: {err} > {bound}"
                            );
                            tightest = tightest.max(err / bound);
                        }
                    }
                }
            }
        }
        assert!(
            tightest > 0.5,
            "the bound is loose: exact/bound at most {tightest}"
        );
    }

    #[test]
    fn a_split_meets_its_tolerance_and_is_the_fewest() {
        let k = ggx_curvature(0.0625);
        let part = |s, a, b| equirect_cell(3, 1, 512, 256, s, a, b);
        for tol in [1e-2, 1e-3, 2e-4] {
            let s = split_for(tol, 16, &k, part);
            let worst = |s: u32| {
                (0..s * s)
                    .map(|p| midpoint_bound(&part(s, p % s, p / s), &k))
                    .fold(0.0, f64::max)
            };
            assert!(worst(s) <= tol, "{tol}: s {s}");
            assert!(
                s == 1 || worst(s - 1) > tol,
                "{tol}: s {s} is not the fewest"
            );
        }
        assert_eq!(split_for(0.0, 16, &k, part), 1);
    }
}

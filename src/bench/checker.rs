//! An independent checker for the generated sun family ([`super::family`]) and any
//! probe: it shares nothing with the fast path but the contract's conventions
//! (`math::direction`, `math::solid_angle`): level 0 by meridian slices of each cube
//! texel's exact footprint, mips >= 1 by every probe texel sub-sampled finely where the
//! kernel varies across it (the brute-force sum with an error bound of ~1e-4 per texel).
//! The strata: every texel within reach of a bright feature, a seeded random draw, and
//! the bench's regular grid.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops, as the kernels'"
)]

use super::family::{angle, uniform_dir, Member};
use crate::compare::{sampled_error, CubeError};
use crate::math::direction::{cube_texel_direction, direction_to_cube_texel, CubeFace};
use crate::math::sequence::SplitMix64;
use crate::texture::equirect::LUMINANCE;
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// The exact mean radiance of `probe` over cube texel (`face`, `i`, `j`) of face `n`, by
/// meridian slices (nothing shared with `math::footprint` but the conventions): at
/// azimuth phi the footprint (the intersection of its edges' four half-spaces) meets the
/// meridian in one arc, found in closed form per edge; in (phi, z = cos theta) solid
/// angle is area, so a probe texel's overlap is the phi-integral of the arc's z-interval
/// within its row. The phi axis is broken at the probe's columns, at the corners'
/// azimuths and wherever an arc end crosses a row boundary (found by bisection), so the
/// integrand is smooth between breaks and Gauss-Legendre is exact to rounding. Near a
/// pole every meridian the footprint reaches is taken (all of them around a pole).
#[must_use]
pub fn exact_level0_texel(probe: &Equirect, face: CubeFace, i: u32, j: u32, n: u32) -> [f64; 3] {
    let (w, h) = (probe.width, probe.height);
    let tc = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let c = [
        face.direction(tc(i), tc(j)).normalize(),
        face.direction(tc(i + 1), tc(j)).normalize(),
        face.direction(tc(i + 1), tc(j + 1)).normalize(),
        face.direction(tc(i), tc(j + 1)).normalize(),
    ];
    let centre = (c[0] + c[1] + c[2] + c[3]).normalize();
    // The inward normals of the edges' great circles.
    let normals: [DVec3; 4] = std::array::from_fn(|k| {
        let m = c[k].cross(c[(k + 1) % 4]);
        if m.dot(centre) < 0.0 {
            -m
        } else {
            m
        }
    });
    // The z-interval of the footprint on the meridian at phi, if it meets it.
    let meridian = |phi: f64| -> Option<(f64, f64)> {
        let e = DVec3::new(phi.cos(), 0.0, phi.sin());
        let (mut lo, mut hi) = (0.0f64, PI);
        for m in &normals {
            // d(theta) = sin(theta) e + cos(theta) y; m.d = A sin + B cos >= 0.
            let (a, b) = (m.dot(e), m.y);
            let t0 = (-b).atan2(a).rem_euclid(PI);
            let rising = a * t0.cos() - b * t0.sin() > 0.0;
            if rising {
                lo = lo.max(t0);
            } else {
                hi = hi.min(t0);
            }
        }
        (lo < hi).then(|| (hi.cos(), lo.cos()))
    };
    let inside = |d: DVec3| normals.iter().all(|m| m.dot(d) >= 0.0);
    let pole = inside(DVec3::Y) || inside(DVec3::NEG_Y);
    let phi_c = centre.z.atan2(centre.x);
    let unwrap = |p: f64| phi_c + (p - phi_c + PI).rem_euclid(2.0 * PI) - PI;
    let mut corner_phis: Vec<f64> = c
        .iter()
        .filter(|d| d.x.hypot(d.z) > 1e-12)
        .map(|d| unwrap(d.z.atan2(d.x)))
        .collect();
    let (lo, hi) = if pole || c.iter().any(|d| d.x.hypot(d.z) <= 1e-12) {
        (phi_c - PI, phi_c + PI)
    } else {
        // An edge's azimuth is monotonic between its corners: the corners bound it.
        let lo = corner_phis.iter().copied().fold(f64::MAX, f64::min);
        let hi = corner_phis.iter().copied().fold(f64::MIN, f64::max);
        (lo, hi)
    };
    let dphi = 2.0 * PI / f64::from(w);
    let row_z = |r: u32| (PI * f64::from(r) / f64::from(h)).cos();
    let row_of = |z: f64| ((z.clamp(-1.0, 1.0).acos() / PI * f64::from(h)) as u32).min(h - 1);
    let mut breaks: Vec<f64> = ((((lo + PI) / dphi).floor() as i64)
        ..=(((hi + PI) / dphi).ceil() as i64))
        .map(|k| k as f64 * dphi - PI)
        .filter(|&p| p > lo && p < hi)
        .collect();
    breaks.append(&mut corner_phis);
    breaks.push(lo);
    breaks.push(hi);
    breaks.sort_by(f64::total_cmp);
    // Where an end of the arc changes row between two breaks, the crossing by bisection.
    let rows_at = |p: f64| meridian(p).map(|(z0, z1)| (row_of(z0), row_of(z1)));
    let mut fine = Vec::new();
    for pair in breaks.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        fine.push(a);
        // The ends nudged inside: at a texel's side that lies on a meridian (the side
        // faces' vertical edges) the arc vanishes at both ends, and two empty ends
        // compare equal however many rows the arc crosses in between (2.7 % off).
        let nudge = 1e-9 * (b - a);
        let mut stack = vec![(a + nudge, b - nudge, 0)];
        while let Some((x, y, depth)) = stack.pop() {
            if y - x < 1e-14 || rows_at(x) == rows_at(y) || depth > 60 {
                if rows_at(x) != rows_at(y) {
                    fine.push(0.5 * (x + y));
                }
                continue;
            }
            if depth > 40 {
                fine.push(0.5 * (x + y));
                continue;
            }
            let m = 0.5 * (x + y);
            stack.push((m, y, depth + 1));
            stack.push((x, m, depth + 1));
        }
    }
    fine.push(hi);
    fine.sort_by(f64::total_cmp);
    let gl = crate::math::quadrature::GaussLegendre::new(8);
    let (mut num, mut den) = ([0.0f64; 3], 0.0f64);
    for pair in fine.windows(2) {
        let (pa, pb) = (pair[0], pair[1]);
        if pb - pa < 1e-15 {
            continue;
        }
        let x = ((0.5 * (pa + pb) + PI) / dphi)
            .floor()
            .rem_euclid(f64::from(w)) as u32;
        for (t, wt) in gl.points(pa, pb) {
            let Some((z0, z1)) = meridian(t) else {
                continue;
            };
            den += wt * (z1 - z0);
            for y in row_of(z1)..=row_of(z0) {
                let len = z1.min(row_z(y)) - z0.max(row_z(y + 1));
                if len > 0.0 {
                    let tex = probe.texel((y * w + x) as usize);
                    for ch in 0..3 {
                        num[ch] += wt * len * f64::from(tex[ch]);
                    }
                }
            }
        }
    }
    num.map(|v| v / den)
}

/// The GGX kernel D(h) max(R.l, 0) of the contract (n = v = R) in terms of mu = R.l, up
/// to a constant that cancels: max(mu, 0) / (a2 + (1 - mu)(1 - a2) / 2)^2 (a2 = 1: the
/// irradiance's clamped cosine).
fn kernel(mu: f64, a2: f64) -> f64 {
    if mu <= 0.0 {
        return 0.0;
    }
    let t = a2 + 0.5 * (1.0 - mu) * (1.0 - a2);
    mu / (t * t)
}

/// Sub-samples per texel side: the midpoint rule's error on a texel of angular size `h`
/// at angle `d` from R is ~ (2/3) (h / (s m))^2 with m = max(alpha, d) the kernel's
/// local scale; `FINENESS` = 100 keeps it near 1e-4 for the bright texels (above 4x the
/// mean luminance, where it counts). Elsewhere `DIM_FINENESS`: over a uniform region the
/// numerator's and denominator's errors are the same fraction and cancel, so only the
/// radiance's variation across the kernel's scale is left (1e-3 of 1e-3).
const FINENESS: f64 = 100.0;
const DIM_FINENESS: f64 = 30.0;
/// Sub-samples per side of a bright texel that R's horizon crosses: the kink's error
/// falls as its square.
const HORIZON_SPLIT: u32 = 64;

/// The mean polar angle, by area, of the band [c - h, c + h]: c + cot(c) (sin h - h cos
/// h) / sin h (from the integrals of x sin(c + x) and sin(c + x) over [-h, h]). A
/// sub-cell sampled at its mid-angle instead errs to first order by its offset, h / 3 in
/// the polar row: at a small R.l that was 1-2 % of a rough mip's value near a polar sun.
fn area_centroid(c: f64, h: f64) -> f64 {
    // sin h - h cos h = h^3 / 3 - h^5 / 30 + h^7 / 840 - ..., by series where it cancels.
    let odd = if h < 1e-2 {
        let h2 = h * h;
        h * h2 * (1.0 / 3.0 - h2 * (1.0 / 30.0 - h2 / 840.0))
    } else {
        h.sin() - h * h.cos()
    };
    let (sc, cc) = c.sin_cos();
    c + cc * odd / (sc * h.sin())
}

/// The contract's P(R) (alpha = GGX alpha; 1 with `irradiance`: I(n), the cosine-weighted
/// mean times 1 as the contract's I(n) is) at each direction in `dirs` (unit), summed
/// over every probe texel, finely sub-sampled where the kernel varies across it.
#[must_use]
pub fn exact_prefiltered(probe: &Equirect, alpha: f64, dirs: &[DVec3]) -> Vec<[f64; 3]> {
    let (w, h) = (probe.width, probe.height);
    let a2 = (alpha * alpha).min(1.0);
    let dphi = 2.0 * PI / f64::from(w);
    let dtheta = PI / f64::from(h);
    let cols: Vec<(f64, f64)> = (0..w)
        .map(|x| {
            let p = dphi * (f64::from(x) + 0.5) - PI;
            (p.cos(), p.sin())
        })
        .collect();
    let texels: Vec<[f64; 3]> = probe.iter().map(|t| t.map(f64::from)).collect();
    let lum = |t: &[f64; 3]| (0..3).map(|c| LUMINANCE[c] * t[c]).sum::<f64>();
    let mean = (0..h)
        .map(|y| {
            let row = &texels[(y * w) as usize..((y + 1) * w) as usize];
            row.iter().map(lum).sum::<f64>()
                * crate::math::solid_angle::equirect_texel_solid_angle(y, w, h)
        })
        .sum::<f64>()
        / (4.0 * PI);
    let fineness: Vec<f64> = texels
        .iter()
        .map(|t| {
            if lum(t) > 4.0 * mean {
                FINENESS
            } else {
                DIM_FINENESS
            }
        })
        .collect();
    dirs.par_iter()
        .map(|&r| {
            let mut num = [0.0f64; 3];
            let mut den = 0.0f64;
            for y in 0..h {
                let (t0, t1) = (dtheta * f64::from(y), dtheta * f64::from(y + 1));
                let tc = area_centroid(0.5 * (t0 + t1), 0.5 * dtheta);
                let (st, ct) = tc.sin_cos();
                let omega = dphi * (t0.cos() - t1.cos());
                // The texel's largest angular size.
                let size = dtheta.max(dphi * t0.sin().max(t1.sin()));
                for x in 0..w {
                    let (cp, sp) = cols[x as usize];
                    let d = DVec3::new(st * cp, ct, st * sp);
                    let mu = r.dot(d);
                    if mu < -size {
                        continue;
                    }
                    let dist = (1.0 - mu).max(0.0).sqrt() * std::f64::consts::SQRT_2;
                    let m = alpha.max(dist).max(1e-6);
                    let k = (y * w + x) as usize;
                    let mut s = ((fineness[k] * size / m).ceil() as u32).clamp(1, 64);
                    // A bright texel R's horizon crosses: the clamp's kink inside it is a
                    // first-order error of each sub-cell it crosses, which no scale of the
                    // smooth kernel bounds; split it finely ([`HORIZON_SPLIT`]). Over a
                    // dim one the kink takes the same fraction from the numerator and
                    // the denominator.
                    if mu.abs() < size && fineness[k] == FINENESS {
                        s = s.max(HORIZON_SPLIT);
                    }
                    let t = &texels[k];
                    let k_sum = if s == 1 {
                        kernel(mu, a2) * omega
                    } else {
                        let mut acc = 0.0;
                        let p0 = dphi * f64::from(x) - PI;
                        for b in 0..s {
                            let (z0, z1) = (
                                (t0 + dtheta * f64::from(b) / f64::from(s)).cos(),
                                (t0 + dtheta * f64::from(b + 1) / f64::from(s)).cos(),
                            );
                            let sub_omega = dphi / f64::from(s) * (z0 - z1);
                            let th = area_centroid(
                                t0 + dtheta * (f64::from(b) + 0.5) / f64::from(s),
                                0.5 * dtheta / f64::from(s),
                            );
                            let (sst, sct) = th.sin_cos();
                            for a in 0..s {
                                let p = p0 + dphi * (f64::from(a) + 0.5) / f64::from(s);
                                let l = DVec3::new(sst * p.cos(), sct, sst * p.sin());
                                acc += kernel(r.dot(l), a2) * sub_omega;
                            }
                        }
                        acc
                    };
                    for c in 0..3 {
                        num[c] += t[c] * k_sum;
                    }
                    den += k_sum;
                }
            }
            num.map(|v| v / den)
        })
        .collect()
}

/// The texels a mip of face `size` is checked at: every texel within `reach` (radians)
/// of a bright feature's extent (at most `counts.bright`, each feature's every k-th
/// beyond its equal share), `random`
/// texels of a seeded uniform draw, and the bench's grid; (bright, random, grid).
#[allow(clippy::type_complexity, reason = "three plain lists")]
#[must_use]
pub fn strata(
    member: &Member,
    size: u32,
    reach: f64,
    counts: Counts,
    seed: u64,
) -> (
    Vec<(CubeFace, u32, u32)>,
    Vec<(CubeFace, u32, u32)>,
    Vec<(CubeFace, u32, u32)>,
) {
    let features = member.features();
    let texel = PI / 2.0 / f64::from(size);
    let reach = reach.max(2.0 * texel);
    // Each feature's texels are thinned on their own, to an equal share of the count:
    // one list thinned as a whole let a large sun's texels take every other place of a
    // small one's, and a wrong texel beside a 0.14 deg sun went unseen.
    let share = counts.bright.div_ceil(features.len().max(1)).max(1);
    let mut bright: Vec<(CubeFace, u32, u32)> = Vec::new();
    for &(c, e) in &features {
        let near: Vec<(CubeFace, u32, u32)> = CubeFace::ALL
            .iter()
            .flat_map(|&f| (0..size).flat_map(move |j| (0..size).map(move |i| (f, i, j))))
            .filter(|&(f, i, j)| angle(cube_texel_direction(f, i, j, size), c) <= e + reach)
            .collect();
        let step = near.len().div_ceil(share).max(1);
        bright.extend(near.into_iter().step_by(step));
    }
    bright.sort_unstable_by_key(|&(f, i, j)| (f.index(), j, i));
    bright.dedup();
    let mut rng = SplitMix64::new(seed ^ 0xc0ffee);
    let draw = (0..counts.random)
        .map(|_| direction_to_cube_texel(uniform_dir(&mut rng), size))
        .collect();
    let g = counts.grid.min(size);
    let at = |k: u32| ((2 * k + 1) * size) / (2 * g);
    let grid = CubeFace::ALL
        .iter()
        .flat_map(|&f| (0..g).flat_map(move |j| (0..g).map(move |i| (f, at(i), at(j)))))
        .collect();
    (bright, draw, grid)
}

/// How many texels each stratum of a mip holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counts {
    /// Most texels of the bright stratum (every k-th beyond).
    pub bright: usize,
    /// Texels of the random draw.
    pub random: usize,
    /// Grid texels per face side.
    pub grid: u32,
}

impl Counts {
    /// What the tests check (seconds per small probe).
    pub const TEST: Counts = Counts {
        bright: 400,
        random: 150,
        grid: 6,
    };
    /// What the bench checks.
    pub const BENCH: Counts = Counts {
        bright: 1200,
        random: 400,
        grid: 12,
    };
}

/// One mip's errors against the checker.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MipCheck {
    /// The mip.
    pub level: usize,
    /// On the bright stratum (`None`: empty).
    pub bright: Option<CubeError>,
    /// On the random draw.
    pub random: CubeError,
    /// On the grid.
    pub grid: CubeError,
    /// 99th percentile of the per-texel relative luminance error over all three.
    pub p99: f64,
    /// The largest per-texel relative luminance error over all three.
    pub max: f64,
}

impl MipCheck {
    /// The worst rel-RMSE of the three strata.
    #[must_use]
    pub fn worst_rmse(&self) -> f64 {
        self.bright
            .map_or(0.0, |e| e.rel_rmse)
            .max(self.random.rel_rmse)
            .max(self.grid.rel_rmse)
    }
}

/// The checker's values at `texels` of the specular chain's mip of face `size` and GGX
/// `alpha` (level 0: `alpha` 0, the exact box filter).
#[must_use]
pub fn checker_values(
    probe: &Equirect,
    level: usize,
    size: u32,
    alpha: f64,
    texels: &[(CubeFace, u32, u32)],
) -> Vec<[f64; 3]> {
    if level == 0 {
        texels
            .par_iter()
            .map(|&(f, i, j)| exact_level0_texel(probe, f, i, j, size))
            .collect()
    } else {
        let dirs: Vec<DVec3> = texels
            .iter()
            .map(|&(f, i, j)| cube_texel_direction(f, i, j, size))
            .collect();
        exact_prefiltered(probe, alpha, &dirs)
    }
}

/// Checks one baked mip against the checker on the member's strata.
#[must_use]
pub fn check_mip(
    member: &Member,
    probe: &Equirect,
    cube: &Cubemap,
    level: usize,
    alpha: f64,
    counts: Counts,
) -> MipCheck {
    let [c] = check_mips(member, probe, [cube], level, alpha, counts);
    c
}

/// [`check_mip`] of several cubes of one mip (e.g. a bake and its copy rounded to half
/// floats), the checker's values computed once.
#[must_use]
pub fn check_mips<const N: usize>(
    member: &Member,
    probe: &Equirect,
    cubes: [&Cubemap; N],
    level: usize,
    alpha: f64,
    counts: Counts,
) -> [MipCheck; N] {
    let size = cubes.first().map_or(1, |c| c.size);
    // The lobe's reach: three lobe radii (2 alpha each); level 0 two texels.
    let reach = if level == 0 { 0.0 } else { 6.0 * alpha };
    let (bright, random, grid) = strata(member, size, reach, counts, member.seed + level as u64);
    let value = |t: &[(CubeFace, u32, u32)]| checker_values(probe, level, size, alpha, t);
    let (vb, vr, vg) = (value(&bright), value(&random), value(&grid));
    let all: Vec<_> = [&bright, &random, &grid]
        .into_iter()
        .flatten()
        .copied()
        .collect();
    let want: Vec<_> = [&vb, &vr, &vg].into_iter().flatten().copied().collect();
    cubes.map(|cube| {
        let pooled = sampled_error(cube, &all, &want);
        MipCheck {
            level,
            bright: (!bright.is_empty()).then(|| sampled_error(cube, &bright, &vb)),
            random: sampled_error(cube, &random, &vr),
            grid: sampled_error(cube, &grid, &vg),
            p99: pooled.p99_rel,
            max: pooled.max_rel,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sequence::SplitMix64;

    /// Two exact level-0 integrals that share nothing but the conventions, the checker's
    /// meridian slices and `math::footprint`'s arcs, agree to rounding on a random probe,
    /// at the poles too (a pole at a corner for even faces, inside the centre texel of odd
    /// ones), and at every texel of a face finer than the probe.
    #[test]
    fn level0_checker_agrees_with_the_exact_footprint() {
        let mut rng = SplitMix64::new(3);
        let (w, h) = (96u32, 48u32);
        let probe = Equirect::from_f32(
            w,
            h,
            3,
            (0..w * h)
                .map(|_| {
                    let v = rng.next_f64() as f32;
                    [v, 1.0 - v, 0.5]
                })
                .collect(),
        );
        let rz: Vec<f64> = (0..=h)
            .map(|r| (PI * f64::from(r) / f64::from(h)).cos())
            .collect();
        // Face 64's texels are narrower than the probe's columns: on the side faces many
        // lie in one column, between two meridian sides, with a row boundary through
        // them (where the checker once missed the row change: 2.7 % off); every one.
        let every = |n: u32| -> Vec<(u32, u32)> { (0..n * n).map(|k| (k % n, k / n)).collect() };
        for n in [1u32, 2, 3, 8, 16, 64] {
            let texels = if n == 64 {
                every(n)
            } else {
                vec![
                    (0, 0),
                    (n / 2, n / 2),
                    (n.saturating_sub(1) / 2, n / 2),
                    (n - 1, 0),
                ]
            };
            for face in CubeFace::ALL {
                for &(i, j) in &texels {
                    let want = exact_level0_texel(&probe, face, i, j, n);
                    let tc = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
                    let c = [
                        (tc(i), tc(j)),
                        (tc(i + 1), tc(j)),
                        (tc(i + 1), tc(j + 1)),
                        (tc(i), tc(j + 1)),
                    ]
                    .map(|(a, b)| face.direction(a, b).normalize());
                    let (mut num, mut den) = (0.0, 0.0);
                    crate::math::footprint::exact_overlaps(&c, w, &rz, |x, y, a| {
                        num += a * f64::from(probe.texel((y * w + x) as usize)[0]);
                        den += a;
                    });
                    let got = num / den;
                    assert!(
                        (got - want[0]).abs() < 1e-9,
                        "n={n} {} ({i},{j}): {got} vs {}",
                        face.name(),
                        want[0]
                    );
                }
            }
        }
    }

    /// The level-0 checker reproduces a constant and the solid angle of a texel.
    #[test]
    fn level0_checker_is_exact_on_a_step() {
        // A probe whose left half is 1 and right half 3: a +Z face texel straddling
        // phi = pi/2 (u = 0.75 is +Z) ... use the seam between columns instead.
        let (w, h) = (64u32, 32u32);
        let probe = Equirect::from_f32(
            w,
            h,
            3,
            (0..w * h)
                .map(|k| if k % w < w / 2 { [1.0; 3] } else { [3.0; 3] })
                .collect(),
        );
        // phi = 0 (u = 0.5, the +X direction) is a column boundary: the +X face's centre
        // texels of an even face split evenly in solid angle.
        let n = 8;
        let left = exact_level0_texel(&probe, CubeFace::PosX, 3, 3, n);
        let right = exact_level0_texel(&probe, CubeFace::PosX, 4, 3, n);
        // +X: a grows towards -z, i.e. phi < 0 (u < 0.5, value 1) for a > 0.
        assert!((left[0] - 3.0).abs() < 1e-12, "{left:?}");
        assert!((right[0] - 1.0).abs() < 1e-12, "{right:?}");
    }
}

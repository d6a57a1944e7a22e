//! The pyramid cut's certificate: after a cube's first sums, each tile's cut is held to an
//! estimate of its error against the tile's own values, and where the estimate exceeds the
//! pyramid's share of the tolerance the terms that carry it are replaced by their four
//! children (one pyramid level finer), down to the top level; those tiles are summed
//! again. Decided once, here, for every backend.
//!
//! A term is a pyramid texel i (mean radiance L_i over solid angle W_i, centre c_i) summed
//! with the kernel at c_i. Its error in P = N / D (N, D: the sums of the numerator and of
//! the weights) is
//!
//!   dP_i = W_i [L_i a_i - P b_i] / D,
//!
//! with a_i the kernel's mean over the texel's light minus its value at c_i, and b_i the
//! same over its area (which is why a uniform neighbourhood cancels: a_i = b_i and
//! sum W_i K_i (L_i - P) = 0). The kernel is a function of mu = R.l alone, so under
//! either weight it is K(mu + x) with x = R.(l - c_i), and its mean is, to second order
//! about x's mean, K(mu + E x) + K''(mu + E x) Var x / 2, from the texel's moments
//! (`SourcePyramid::light_moments`, from the top level's texels). Expanding about the
//! mean, not about c_i, keeps a light that lies along one side of a coarse texel exact
//! to first order: a strip across an 11 deg texel 40 deg from a narrow lobe's centre
//! errs by 13 % of the term, which a Taylor series about c_i put at 1 % (family member
//! 8000027, mip 1 off by 1.7 %). A top-level texel is taken as uniform and isotropic,
//! a_i = b_i = s^2 / 4 Lap K for mean squared radius s^2 = W_i / 6 (a square of its solid
//! angle), the spherical Laplacian of K(mu) being (1 - mu^2) K'' - 2 mu K'. Across the horizon, where
//! K = max(., 0) has a kink of slope K'(0), the texel's convex mean adds
//! K'(0) (rho - |mu|)^2 / (4 rho) to both. The terms are signed, so the estimate keeps the
//! cancellations that make a cut accurate. It is taken at the tile's centre and corners,
//! with P there from the first sums and the pyramid's own mean (without the sparse set,
//! which is summed exactly) from the cut; a term far brighter than the pyramid's mean,
//! whose kink's line can pass between the points, is also held at its kink's worst over
//! the tile (`BAND`).

#![allow(
    clippy::needless_range_loop,
    reason = "per-point and per-channel loops over parallel arrays, as the kernels'"
)]

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::source::SourcePyramid;
use crate::plan::tiles::{collect_runs, level_offsets, tiles_per_side, TileRuns, TILE};
use crate::texture::equirect::LUMINANCE;
use crate::texture::Cubemap;
use glam::DVec3;
use rayon::prelude::*;

/// What the certificate changed.
#[derive(Clone, Debug, Default)]
pub struct Certified {
    /// Every tile's runs (the refined ones replaced).
    pub runs: TileRuns,
    /// The tiles whose runs changed, ascending.
    pub tiles: Vec<u32>,
}

/// The kernel of the fast path as a function of mu = R.l, up to a constant
/// (`plan::fast::KernelCut`): K = mu / t^2, t = a2 + c (1 - mu), for mu > 0.
#[derive(Clone, Copy)]
struct Kernel {
    a2: f64,
    c: f64,
    /// K'(0) = 1 / (a2 + c)^2, the slope of the kink at the horizon (once per kernel:
    /// every term's estimate reads it).
    kink: f64,
}

impl Kernel {
    /// The kernel for alpha^2 = `a2` (<= 1): c = (1 - a2) / 2.
    fn new(a2: f64) -> Self {
        let c = 0.5 * (1.0 - a2);
        Kernel {
            a2,
            c,
            kink: 1.0 / (a2 + c).powi(2),
        }
    }

    /// (K, K', K'', Lap K) at mu on the unit sphere (K and its derivatives in mu:
    /// K' = 1 / t^2 + 2 c mu / t^3, K'' = 4 c / t^3 + 6 c^2 mu / t^4), all 0 for mu <= 0.
    fn at(self, mu: f64) -> (f64, f64, f64, f64) {
        if mu <= 0.0 {
            return (0.0, 0.0, 0.0, 0.0);
        }
        let inv = 1.0 / (self.a2 + self.c * (1.0 - mu));
        let (i2, i3) = (inv * inv, inv * inv * inv);
        let k1 = i2 + 2.0 * self.c * mu * i3;
        let k2 = (4.0 * self.c + 6.0 * self.c * self.c * mu * inv) * i3;
        (mu * i2, k1, k2, (1.0 - mu * mu) * k2 - 2.0 * mu * k1)
    }
}

/// K, K', K'' at one point of a tile for one term, with the term's mu = R.c_i there:
/// the cut's sums evaluate them first, and the term's estimate reads them again.
type KernelAt = (f64, f64, f64, f64);

/// [`Kernel::at`] with mu in front: what [`TermError::at_with`] takes.
fn kernel_at(kernel: Kernel, mu: f64) -> KernelAt {
    let (k0, k1, k2, _) = kernel.at(mu);
    (mu, k0, k1, k2)
}

/// x = R.(d - c)'s mean and mean square under one weight of a texel's
/// `LightMoments` (its first moment, then its second: xx, yy, zz, xy, xz, yz).
fn moments_along(m: &[f64; 9], r: DVec3) -> (f64, f64) {
    let x = r.x * m[0] + r.y * m[1] + r.z * m[2];
    let x2 = r.x * r.x * m[3]
        + r.y * r.y * m[4]
        + r.z * r.z * m[5]
        + 2.0 * (r.x * r.y * m[6] + r.x * r.z * m[7] + r.y * r.z * m[8]);
    (x, x2)
}

/// A term of a tile's cut: pyramid level and index in it.
type Term = (usize, u32);

/// The tile's five points (centre and corner texels) and its band: per point its
/// first-sum values and the pyramid's own mean there; the band (slot [`BAND`]) holds
/// what the points can miss.
struct Points {
    dirs: [DVec3; 5],
    own: [[f64; 3]; 5],
    /// The tolerance times the first-sum value times D, per point and channel; at
    /// [`BAND`] the least over the points.
    allowed: [[f64; 3]; SLOTS],
    /// The tile's angular radius about its centre (radians).
    reach: f64,
}

/// The estimate's slots: the five points, then the band.
const SLOTS: usize = 6;

/// The band's slot: a term much brighter than the pyramid's mean errs by its kink along
/// the great circle where R's horizon crosses it, a line that can pass between the five
/// points (a sun's rim in a level-16 texel at R.l ~ 0: 0.84 % at a texel of mip 3 whose
/// tile's points saw nothing; blender_studio's mip 1 at 128, 0.53 %). Such a term, where
/// the line meets the tile and no point lies within half its radius of it, is held at
/// its kink's worst, K'(0) rho / 4, with no cancellation; dimmer terms' kinks form rings
/// that every point sees.
const BAND: usize = 5;

/// A term is held in the band where its luminance exceeds the pyramid's mean over the
/// sphere by this factor.
const BAND_RATIO: f64 = 4.0;

/// One term's error estimate (module doc): its texel's data, read once for the points.
struct TermError {
    /// Solid angle W_i (sr).
    w: f64,
    /// Mean radiance L_i, per channel.
    l_i: [f64; 3],
    /// Its direction c_i.
    d: DVec3,
    /// Half-diagonal (radians, at the face's centre).
    rho: f64,
    /// Its light's and its area's moments (f64), below the top level; a top-level
    /// texel, uniform and not refinable, is taken as isotropic (its mean squared radius
    /// that of a square of its solid angle, W_i / 6), which spares the certificate its
    /// moments per point.
    moments: Option<[[f64; 9]; 2]>,
}

impl TermError {
    /// Term `(l, i)`, at `g` in `pyramid.all()` (`offsets`: `level_offsets` of its sizes).
    fn new(pyramid: &SourcePyramid, offsets: &[u32], (l, i): Term) -> Self {
        let sizes = pyramid.sizes();
        let g = (offsets[l] + i) as usize;
        let all = pyramid.all();
        let w = f64::from(all.omega[g]);
        TermError {
            w,
            l_i: std::array::from_fn(|c| f64::from(all.weighted[c][g]) / w),
            d: DVec3::new(
                f64::from(all.dir[0][g]),
                f64::from(all.dir[1][g]),
                f64::from(all.dir[2][g]),
            ),
            rho: std::f64::consts::SQRT_2 / f64::from(sizes[l]),
            moments: pyramid
                .light_moments(g)
                .map(|m| [m.light.map(f64::from), m.area.map(f64::from)]),
        }
    }

    /// W_i (L_i a_i - P b_i) at R, per channel, for the pyramid's own mean `own` = P
    /// there (0 where the texel is wholly below R's horizon).
    #[cfg(test)]
    fn at(&self, kernel: Kernel, r: DVec3, own: [f64; 3]) -> [f64; 3] {
        self.at_with(kernel, r, kernel_at(kernel, r.dot(self.d)), own)
    }

    /// [`TermError::at`] given the kernel at mu = R.c_i (`kernel_at`).
    fn at_with(
        &self,
        kernel: Kernel,
        r: DVec3,
        (mu, k0, k1, k2): KernelAt,
        own: [f64; 3],
    ) -> [f64; 3] {
        let rho = self.rho;
        if mu < -rho {
            return [0.0; 3];
        }
        // K(R.l) = K(mu + x), x = R.(l - c_i): the kernel's mean under each weight to
        // second order about x's mean (exact for a point: a light along one side of a
        // coarse texel is far from its centre). Where x's mean is small against the
        // kernel's scale (K'' x / K' < 1/20: the rational K's higher derivatives grow by
        // the same ratio per order) the series about c_i is the same to a few percent of
        // the term's error, and cheaper.
        let mean_of = |m: &[f64; 9]| {
            let (x, x2) = moments_along(m, r);
            if (k2 * x).abs() < 0.05 * k1 {
                k1 * x + 0.5 * k2 * x2
            } else {
                let (k, _, k2m, _) = kernel.at(mu + x);
                k + 0.5 * k2m * (x2 - x * x).max(0.0) - k0
            }
        };
        let (lit, area) = match &self.moments {
            Some([light, area]) => (mean_of(light), mean_of(area)),
            None => {
                // A uniform texel of mean squared radius s^2 errs by s^2 / 4 Lap K.
                let lap = (1.0 - mu * mu) * k2 - 2.0 * mu * k1;
                let e = 0.25 * (self.w / 6.0) * lap;
                (e, e)
            }
        };
        let kink = if mu.abs() < rho {
            kernel.kink * (rho - mu.abs()).powi(2) / (4.0 * rho)
        } else {
            0.0
        };
        std::array::from_fn(|c| {
            let (l, own) = (self.l_i[c], own[c]);
            self.w * (l * lit - own * area + (l - own) * kink)
        })
    }
}

/// Holds every tile of `runs` (a cut of `pyramid` for a cube of face `size`, GGX `alpha`,
/// 1 for the clamped cosine) to the estimate above against the first sums `values`, at
/// `tolerance` (a fraction of each texel's value).
#[must_use]
pub fn certify(
    pyramid: &SourcePyramid,
    runs: &TileRuns,
    size: u32,
    alpha: f64,
    values: &Cubemap,
    tolerance: f64,
) -> Certified {
    let a2 = (alpha * alpha).min(1.0);
    let kernel = Kernel::new(a2);
    let sizes = pyramid.sizes();
    let offsets = level_offsets(sizes);
    let all = pyramid.all();
    let per_side = tiles_per_side(size);
    let t = TILE.min(size);
    let term_at = |(l, i): Term| (offsets[l] + i) as usize;
    let dir = |g: usize| {
        DVec3::new(
            f64::from(all.dir[0][g]),
            f64::from(all.dir[1][g]),
            f64::from(all.dir[2][g]),
        )
    };
    let lum = |v: [f64; 3]| (0..3).map(|c| LUMINANCE[c] * v[c]).sum::<f64>();
    let mean = pyramid.mean_luminance();
    // A term's estimated error at the five points (per channel, unnormalised: over D).
    // `at`: the kernel at the five points where the cut's sums have it (else None).
    let contribution = |term: Term, pts: &Points, at: Option<&[KernelAt; 5]>| {
        let t = TermError::new(pyramid, &offsets, term);
        let mut out = [[0.0f64; 3]; SLOTS];
        if pts.dirs[0].dot(t.d).abs() < t.rho + pts.reach
            && lum(t.l_i) > BAND_RATIO * mean
            && pts.dirs.iter().all(|r| r.dot(t.d).abs() >= 0.5 * t.rho)
        {
            let kink = kernel.kink * t.rho / 4.0;
            for c in 0..3 {
                out[BAND][c] = t.w * (t.l_i[c] - pts.own[0][c]).max(0.0) * kink;
            }
        }
        for (p, r) in pts.dirs.iter().enumerate() {
            let k = at.map_or_else(|| kernel_at(kernel, r.dot(t.d)), |a| a[p]);
            out[p] = t.at_with(kernel, *r, k, pts.own[p]);
        }
        out
    };
    // The largest share of the allowed error (tolerance x value x D) over points and
    // channels.
    let share = |v: &[[f64; 3]; SLOTS], pts: &Points| -> f64 {
        let mut worst = 0.0f64;
        for p in 0..SLOTS {
            for c in 0..3 {
                let allowed = pts.allowed[p][c];
                if allowed > 0.0 {
                    worst = worst.max(v[p][c].abs() / allowed);
                }
            }
        }
        worst
    };
    let results: Vec<(Vec<[u32; 2]>, bool)> = (0..6 * per_side * per_side)
        .into_par_iter()
        .map(|k| {
            let own_runs = runs.of_tile(k as usize);
            let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
            let (ti, tj) = (k % per_side, (k / per_side) % per_side);
            let texels = [
                (ti * t + t / 2, tj * t + t / 2),
                (ti * t, tj * t),
                (ti * t + t - 1, tj * t),
                (ti * t, tj * t + t - 1),
                (ti * t + t - 1, tj * t + t - 1),
            ];
            let mut terms: Vec<Term> = Vec::new();
            for &[a, b] in own_runs {
                for g in a..b {
                    let l = offsets.iter().rposition(|&o| o <= g).unwrap_or(0);
                    terms.push((l, g - offsets[l]));
                }
            }
            let dirs = texels.map(|(i, j)| cube_texel_direction(face, i, j, size));
            // The pyramid's own mean and the weights' sum at the points, over the cut.
            let (mut num, mut den) = ([[0.0f64; 3]; 5], [0.0f64; 5]);
            let mut kernels: Vec<[KernelAt; 5]> = Vec::with_capacity(terms.len());
            for &term in &terms {
                let g = term_at(term);
                let d = dir(g);
                let at = dirs.map(|r| kernel_at(kernel, r.dot(d)));
                kernels.push(at);
                for p in 0..5 {
                    let kv = at[p].1;
                    den[p] += kv * f64::from(all.omega[g]);
                    for c in 0..3 {
                        num[p][c] += kv * f64::from(all.weighted[c][g]);
                    }
                }
            }
            // The tile's reach: its corner texels' centres, and half a texel's diagonal.
            let reach = dirs[1..]
                .iter()
                .map(|d| d.angle_between(dirs[0]))
                .fold(0.0, f64::max)
                + std::f64::consts::FRAC_PI_4 * std::f64::consts::SQRT_2 / f64::from(size);
            let mut pts = Points {
                dirs,
                own: [[0.0; 3]; 5],
                allowed: [[0.0; 3]; SLOTS],
                reach,
            };
            let mut lit = false;
            for p in 0..5 {
                let v = values.get(face, texels[p].0, texels[p].1).map(f64::from);
                // A channel at 0 is held relative to a thousandth of the luminance.
                let floor = 1e-3 * lum(v);
                lit |= lum(v) > 0.0;
                pts.allowed[p] = v.map(|x| tolerance * x.max(floor) * den[p]);
                pts.own[p] = std::array::from_fn(|c| {
                    if den[p] > 0.0 {
                        num[p][c] / den[p]
                    } else {
                        0.0
                    }
                });
            }
            if !lit {
                return (own_runs.to_vec(), false);
            }
            pts.allowed[BAND] = std::array::from_fn(|c| {
                (0..5)
                    .map(|p| pts.allowed[p][c])
                    .fold(f64::INFINITY, f64::min)
            });
            let mut changed = false;
            // Each term's contribution, kept with it so that a refinement only evaluates
            // the new terms; the sums over the cut updated as terms are replaced.
            let mut per: Vec<[[f64; 3]; SLOTS]> = terms
                .iter()
                .zip(&kernels)
                .map(|(&t, at)| contribution(t, &pts, Some(at)))
                .collect();
            let refinable_share =
                |t: Term, v: &[[f64; 3]; SLOTS]| if t.0 > 0 { share(v, &pts) } else { 0.0 };
            // Each term's own share, wanted only where the tile is refined (most tiles
            // pass as they are): taken at the first refinement.
            let mut shares: Vec<f64> = Vec::new();
            let mut sums = [[0.0f64; 3]; SLOTS];
            for v in &per {
                for p in 0..SLOTS {
                    for c in 0..3 {
                        sums[p][c] += v[p][c];
                    }
                }
            }
            for _round in 0..sizes.len() {
                if share(&sums, &pts) <= 1.0 {
                    break;
                }
                if !changed {
                    shares = terms
                        .iter()
                        .zip(&per)
                        .map(|(&t, v)| refinable_share(t, v))
                        .collect();
                }
                // Refine the terms that carry the most of it: every refinable term whose
                // own share is at least an eighth of the largest.
                let top = shares.iter().copied().fold(0.0f64, f64::max);
                if top <= 0.0 {
                    break;
                }
                let mut next = Vec::with_capacity(terms.len() + 12);
                let mut next_per = Vec::with_capacity(terms.len() + 12);
                let mut next_shares = Vec::with_capacity(terms.len() + 12);
                for (k, &(l, i)) in terms.iter().enumerate() {
                    if shares[k] >= top / 8.0 {
                        for p in 0..SLOTS {
                            for c in 0..3 {
                                sums[p][c] -= per[k][p][c];
                            }
                        }
                        for child in (0..4).map(|c| (l - 1, 4 * i + c)) {
                            let v = contribution(child, &pts, None);
                            for p in 0..SLOTS {
                                for c in 0..3 {
                                    sums[p][c] += v[p][c];
                                }
                            }
                            next.push(child);
                            next_shares.push(refinable_share(child, &v));
                            next_per.push(v);
                        }
                    } else {
                        next.push((l, i));
                        next_per.push(per[k]);
                        next_shares.push(shares[k]);
                    }
                }
                terms = next;
                per = next_per;
                shares = next_shares;
                changed = true;
            }
            if !changed {
                return (own_runs.to_vec(), false);
            }
            let mut out: Vec<[u32; 2]> = Vec::new();
            for term in terms {
                let g = term_at(term) as u32;
                match out.last_mut() {
                    Some(r) if r[1] == g => r[1] = g + 1,
                    _ => out.push([g, g + 1]),
                }
            }
            (out, true)
        })
        .collect();
    let tiles = results
        .iter()
        .enumerate()
        .filter(|(_, r)| r.1)
        .map(|(k, _)| k as u32)
        .collect();
    Certified {
        runs: collect_runs(results.into_iter().map(|r| r.0).collect()),
        tiles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::solid_angle::cube_texel_solid_angle;
    use crate::plan::tiles::source_index;

    /// A face-64 sky of 1 with an area strip of 200 (10 deg high in azimuth's span,
    /// 2.8 deg wide: family member 8000027's) and a 3 deg disc of 5000.
    fn strip_cube() -> Cubemap {
        let n = 64;
        let mut c = Cubemap::new(n);
        for (face, i, j, d) in Cubemap::texel_directions(n).collect::<Vec<_>>() {
            let (phi, theta) = (d.z.atan2(d.x), d.y.acos());
            let mut v = 1.0;
            if (-0.2755..0.3042).contains(&phi) && (0.6789..0.7276).contains(&theta) {
                v = 200.0;
            }
            if d.angle_between(DVec3::new(-0.6, -0.3, 0.74).normalize()) < 0.05 {
                v = 5000.0;
            }
            let k = c.index(face, i, j);
            c.texels[k] = [v; 3];
        }
        c
    }

    /// `TermError::at`'s estimate against the term's error integrated exactly (each top
    /// texel constant, 8 x 8 sub-cells of exact solid angle), over every term of levels
    /// 1-3 (faces 32-8) that holds strip or disc, and every 97th sky term, at R 10-60
    /// deg from it (at least two half-diagonals, as a cut's terms are), for a narrow, a
    /// middle and a rough lobe: within a quarter of the exact error plus the series'
    /// remainder, 2 u^3 of the term (u: x's spread over the kernel's scale t / c).
    /// Planted: the estimate halved fails; the previous estimate (the light's centroid
    /// offset to first order, the area's spread for the light's) fails.
    #[test]
    fn the_estimate_carries_each_term_s_exact_error() {
        let cube = strip_cube();
        let pyramid = SourcePyramid::from_cube(&cube, 64);
        let sizes = pyramid.sizes().to_vec();
        let n = sizes[0];
        let sub = 8;
        // Top-level index -> (face, i, j).
        let mut place = vec![(CubeFace::PosX, 0, 0); (6 * n * n) as usize];
        for face in CubeFace::ALL {
            for j in 0..n {
                for i in 0..n {
                    place[source_index(face.index(), i, j, n)] = (face, i, j);
                }
            }
        }
        let own = [1.0; 3];
        let (mut worst, mut checked) = (0.0f64, 0);
        for alpha in [0.02f64, 0.1, 0.4] {
            let a2 = alpha * alpha;
            let kernel = Kernel::new(a2);
            for l in 1..=3usize {
                let count = 6 * sizes[l] * sizes[l];
                let mut sky = 0;
                for i in 0..count {
                    let t = TermError::new(&pyramid, &level_offsets(&sizes), (l, i));
                    let bright = t.l_i[0] > 1.5;
                    if !bright {
                        sky += 1;
                        if sky % 97 != 0 {
                            continue;
                        }
                    }
                    let span = 4u32.pow(l as u32);
                    let axis = t.d.any_orthonormal_vector();
                    for (ka, angle) in [10.0f64, 20.0, 35.0, 60.0].iter().enumerate() {
                        for az in 0..8 {
                            let phi =
                                std::f64::consts::TAU * (f64::from(az) + 0.37 * ka as f64) / 8.0;
                            let off = glam::DQuat::from_axis_angle(t.d, phi) * axis;
                            let r = (glam::DQuat::from_axis_angle(off, angle.to_radians()) * t.d)
                                .normalize();
                            let mu = r.dot(t.d);
                            if mu < 2.0 * t.rho || angle.to_radians() < 2.0 * t.rho {
                                continue;
                            }
                            let (kc, ..) = kernel.at(mu);
                            let (mut num, mut den) = (0.0, 0.0);
                            for q in i * span..(i + 1) * span {
                                let (face, qi, qj) = place[q as usize];
                                let lq = cube.get(face, qi, qj)[0] as f64;
                                for b in 0..sub {
                                    for a in 0..sub {
                                        let (si, sj) = (qi * sub + a, qj * sub + b);
                                        let d = cube_texel_direction(face, si, sj, n * sub);
                                        let w = cube_texel_solid_angle(si, sj, n * sub);
                                        let (k, ..) = kernel.at(r.dot(d));
                                        num += k * w * lq;
                                        den += k * w;
                                    }
                                }
                            }
                            let value = kc * t.w * t.l_i[0];
                            let exact = (num - value) - own[0] * (den - kc * t.w);
                            let est = t.at(kernel, r, own)[0];
                            // The second-order series' remainder: u^3 of the term, u the
                            // spread of x against the kernel's scale t / c.
                            let x2 = t
                                .moments
                                .iter()
                                .flatten()
                                .map(|m| moments_along(m, r).1)
                                .fold(0.0, f64::max);
                            let u = kernel.c * x2.sqrt() / (kernel.a2 + kernel.c * (1.0 - mu));
                            let allowed = 0.25 * exact.abs() + 2.0 * u.powi(3) * value;
                            let miss = (est - exact).abs() / allowed;
                            assert!(
                                miss <= 1.0,
                                "alpha {alpha} level {l} term {i} at {angle} deg: estimate \
                                 {est:.4e}, exact {exact:.4e} (term {value:.4e}, u {u:.3})"
                            );
                            checked += 1;
                            worst = worst.max(miss);
                        }
                    }
                }
            }
        }
        eprintln!("{checked} term-points, worst {worst:.3} of the allowed miss");
        assert!(checked > 1000);
    }
}

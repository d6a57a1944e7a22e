//! The pyramid cut's certificate: after a cube's first sums, each tile's cut is held to an
//! estimate of its error against the tile's own values, and where the estimate exceeds the
//! pyramid's share of the tolerance the terms that carry it are replaced by their four
//! children (one pyramid level finer), down to the top level; those tiles are summed
//! again. Decided once, here, for every backend.
//!
//! A term is a pyramid texel i (mean radiance L_i over solid angle W_i, centre c_i) summed
//! with the kernel at c_i. Its error in P = N / D (N, D: the sums of the numerator and of
//! the weights) is, to second order,
//!
//!   dP_i = W_i [(L_i - P) e_i + L_i K'(mu) (R - mu c_i) . delta_i] / D,
//!
//! with e_i the kernel's mean over the texel minus its value at the centre, the same for
//! N and D (which is why a uniform neighbourhood cancels: sum W_i K_i (L_i - P) = 0), and
//! delta_i the offset of the texel's luminance centroid from its geometric one
//! (`SourcePyramid::centroid_offsets`, from the top level's texels). For a texel of mean
//! squared radius s^2 = rho^2 / 3 (rho its half-diagonal) e_i = s^2 / 4 Lap K, the
//! spherical Laplacian of K(mu) being (1 - mu^2) K'' - 2 mu K' in mu = R.l; across the
//! horizon, where K = max(., 0) has a kink of slope K'(0), the texel's convex mean adds
//! K'(0) (rho - |mu|)^2 / (4 rho). Both terms are signed (delta_i is known as a
//! vector), so the estimate keeps the cancellations that make a cut accurate. It is
//! taken at the tile's centre and corners, with P there from the first sums and the
//! pyramid's own mean (without the sparse set, which is summed exactly) from the cut;
//! a term far brighter than the pyramid's mean, whose kink's line can pass between the
//! points, is also held at its kink's worst over the tile (`BAND`).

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
}

impl Kernel {
    /// (K, K', Lap K) at mu on the unit sphere (K and its derivatives in mu:
    /// K' = 1 / t^2 + 2 c mu / t^3, K'' = 4 c / t^3 + 6 c^2 mu / t^4).
    fn at(self, mu: f64) -> (f64, f64, f64) {
        let m = mu.max(0.0);
        let t = self.a2 + self.c * (1.0 - m);
        let (t2, t3) = (t * t, t * t * t);
        let k1 = 1.0 / t2 + 2.0 * self.c * m / t3;
        let k2 = 4.0 * self.c / t3 + 6.0 * self.c * self.c * m / (t2 * t2);
        let sin2 = (1.0 - mu * mu).max(0.0);
        if mu <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        (m / t2, k1, sin2 * k2 - 2.0 * mu * k1)
    }

    /// K'(0): the slope of the kink at the horizon.
    fn kink(self) -> f64 {
        1.0 / (self.a2 + self.c).powi(2)
    }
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
    let kernel = Kernel {
        a2,
        c: 0.5 * (1.0 - a2),
    };
    let sizes = pyramid.sizes();
    let offsets = level_offsets(sizes);
    let all = pyramid.all();
    let shift = pyramid.centroid_offsets();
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
    let contribution = |term: Term, pts: &Points| -> [[f64; 3]; SLOTS] {
        let g = term_at(term);
        let rho = std::f64::consts::SQRT_2 / f64::from(sizes[term.0]);
        let s2 = rho * rho / 3.0;
        let w = f64::from(all.omega[g]);
        let l_i: [f64; 3] = std::array::from_fn(|c| f64::from(all.weighted[c][g]) / w);
        let delta = DVec3::from_array(shift[g].map(f64::from));
        let d = dir(g);
        let mut out = [[0.0f64; 3]; SLOTS];
        if pts.dirs[0].dot(d).abs() < rho + pts.reach
            && lum(l_i) > BAND_RATIO * mean
            && pts.dirs.iter().all(|r| r.dot(d).abs() >= 0.5 * rho)
        {
            let kink = kernel.kink() * rho / 4.0;
            for c in 0..3 {
                out[BAND][c] = w * (l_i[c] - pts.own[0][c]).max(0.0) * kink;
            }
        }
        for (p, r) in pts.dirs.iter().enumerate() {
            let mu = r.dot(d);
            if mu < -rho {
                continue;
            }
            let (_, k1, lap) = kernel.at(mu);
            // grad_l K(R.l) = K'(mu) (R - mu l), along the centroid's offset.
            let first = k1 * (*r - mu * d).dot(delta);
            let mut e = 0.25 * s2 * lap;
            if mu.abs() < rho {
                e += kernel.kink() * (rho - mu.abs()).powi(2) / (4.0 * rho);
            }
            for c in 0..3 {
                out[p][c] = w * ((l_i[c] - pts.own[p][c]) * e + l_i[c] * first);
            }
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
            for &term in &terms {
                let g = term_at(term);
                let d = dir(g);
                for (p, r) in dirs.iter().enumerate() {
                    let (kv, _, _) = kernel.at(r.dot(d));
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
            let mut per: Vec<[[f64; 3]; SLOTS]> =
                terms.iter().map(|&t| contribution(t, &pts)).collect();
            let refinable_share =
                |t: Term, v: &[[f64; 3]; SLOTS]| if t.0 > 0 { share(v, &pts) } else { 0.0 };
            let mut shares: Vec<f64> = terms
                .iter()
                .zip(&per)
                .map(|(&t, v)| refinable_share(t, v))
                .collect();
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
                            let v = contribution(child, &pts);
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

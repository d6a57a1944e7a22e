//! The sources every backend's specular and irradiance kernels sum: the sparse set of
//! the probe's brightest texels (summed exactly) and the box-filtered source pyramid of
//! the rest, both as f32 structure-of-arrays. Which texels are sparse, and how the
//! pyramid is merged, are decisions made once here for both backends.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernels"
)]

use crate::math::cell::{
    equirect_cell, equirect_part_rows, equirect_parts, ggx_curvature, split_for, Cell, Curvature,
    PartRow,
};
use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::math::solid_angle::{
    cube_texel_solid_angle, equirect_texel_solid_angle, face_area_integral,
};
use crate::plan::moments::{light_moments, LightMoments, Texels, TopTexels};
use crate::plan::tiles::source_index;
use crate::texture::equirect::LUMINANCE;
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;
use rayon::prelude::*;

/// A set of source texels as f32 structure-of-arrays (the layout the WGSL kernels read
/// too): unit direction, radiance times solid angle, solid angle (sr). A cube level is in
/// `plan::fast::source_index` order; the sparse set in brightness order.
#[derive(Clone, Debug, Default)]
pub struct SourceSet {
    /// Face size of a cube level; 0 for the sparse set.
    pub size: u32,
    /// Direction components.
    pub dir: [Vec<f32>; 3],
    /// Radiance x solid angle, RGB.
    pub weighted: [Vec<f32>; 3],
    /// Solid angle.
    pub omega: Vec<f32>,
    /// Per texel of the sparse set, its mean squared chord distance from its direction
    /// (`math::cell::Cell::m2`): how far its directions spread, which the kernels use to
    /// take the horizon's kink as the texel's mean ([`horizon_ramp`]). Empty: every
    /// texel a point (the pyramid's levels, whose kink the certificate bounds).
    pub spread: Vec<f32>,
}

/// The mean of max(mu, 0) over a texel whose R.l is mu at its direction and spreads with
/// variance `e2` / 3 (`e2` = 1.5 m2 (1 - mu^2): the texel's second moment `m2` taken as
/// isotropic, projected on R's tangent): mu uniform on [mu - e, mu + e], so (mu + e)^2 /
/// (4 e) where the texel straddles the horizon (|mu| < e) and max(mu, 0) elsewhere. The
/// point sample's kink error is first order in the texel's size; this mean leaves the
/// texel's shape against the uniform spread: at most 0.35 of the point's worst error
/// off the poles, 0.6 of it on the polar wedges, whose spread is not isotropic
/// (`tests::the_horizon_ramp_takes_the_clamp_as_the_texels_mean`). The kernels of both
/// backends inline the same formula.
#[must_use]
pub fn horizon_ramp(mu: f32, e2: f32) -> f32 {
    if mu * mu < e2 {
        let e = e2.sqrt();
        let p = mu + e;
        p * p / (4.0 * e)
    } else {
        mu.max(0.0)
    }
}

impl SourceSet {
    /// Number of texels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    pub(crate) fn push(&mut self, dir: DVec3, radiance: [f64; 3], omega: f64) {
        for (c, v) in self.dir.iter_mut().zip(dir.to_array()) {
            c.push(v as f32);
        }
        for (c, v) in self.weighted.iter_mut().zip(radiance) {
            c.push((v * omega) as f32);
        }
        self.omega.push(omega as f32);
    }

    /// [`SourceSet::push`] of a texel (or part of one) with its spread `m2`.
    pub(crate) fn push_cell(&mut self, dir: DVec3, radiance: [f64; 3], omega: f64, m2: f64) {
        self.push(dir, radiance, omega);
        self.spread.push(m2 as f32);
    }

    /// The texels of a box-filtered cube level, in `source_index` order.
    pub(crate) fn from_cube(c: &Cubemap) -> Self {
        let n = c.size;
        let count = 6 * (n * n) as usize;
        let mut order = vec![(0usize, 0u32, 0u32); count];
        for face in CubeFace::ALL {
            for j in 0..n {
                for i in 0..n {
                    order[source_index(face.index(), i, j, n)] = (face.index(), i, j);
                }
            }
        }
        let mut set = SourceSet {
            size: n,
            ..SourceSet::default()
        };
        for (f, i, j) in order {
            let face = CubeFace::ALL[f];
            let t = c.get(face, i, j);
            set.push(
                cube_texel_direction(face, i, j, n),
                t.map(f64::from),
                cube_texel_solid_angle(i, j, n),
            );
        }
        set
    }
}

/// The box-filtered source cubes, largest first, concatenated in that order (what the
/// kernels sum, by the runs of `plan::fast::TileRuns`), with each merged texel's
/// [`LightMoments`] (what the certification's error estimate needs, `plan::certify`).
#[derive(Clone, Debug)]
pub struct SourcePyramid {
    all: SourceSet,
    sizes: Vec<u32>,
    moments: Vec<LightMoments>,
    mean: f64,
}

impl SourcePyramid {
    /// The pyramid of the box-filtered source `top`, merged down until its top is at most
    /// `max_size` (the larger levels are not kept), then to 8.
    #[must_use]
    pub fn from_cube(top: &Cubemap, max_size: u32) -> Self {
        let mut all = SourceSet::default();
        let mut sizes = Vec::new();
        // The merged levels; the top is read where it is (no copy of a level-0-sized cube).
        let mut merged: Option<Cubemap> = None;
        loop {
            let cube = merged.as_ref().unwrap_or(top);
            if cube.size <= max_size.max(8) {
                let l = SourceSet::from_cube(cube);
                for c in 0..3 {
                    all.dir[c].extend_from_slice(&l.dir[c]);
                    all.weighted[c].extend_from_slice(&l.weighted[c]);
                }
                all.omega.extend_from_slice(&l.omega);
                sizes.push(cube.size);
            }
            if cube.size <= 8 {
                break;
            }
            merged = Some(merge_2x2(cube));
        }
        let moments = light_moments(
            Texels {
                dir: &all.dir,
                weighted: &all.weighted,
                omega: &all.omega,
            },
            &sizes,
            &TopTexels::new(sizes.first().copied().unwrap_or(0)),
        );
        // The mean luminance over the top level (each texel's luminance x solid angle).
        let top = sizes.first().map_or(0, |&n| 6 * (n * n) as usize);
        let mean = (0..top)
            .map(|g| {
                (0..3)
                    .map(|c| LUMINANCE[c] * f64::from(all.weighted[c][g]))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (4.0 * std::f64::consts::PI);
        SourcePyramid {
            all,
            sizes,
            moments,
            mean,
        }
    }

    /// The [`LightMoments`] of texel `g` (in [`SourcePyramid::all`]'s order): where its
    /// radiance lies within it, and its area. `None` on the top level, whose texels are
    /// uniform (the certificate takes them as isotropic).
    #[must_use]
    pub fn light_moments(&self, g: usize) -> Option<LightMoments> {
        let top = self.sizes.first().map_or(0, |&n| 6 * (n * n) as usize);
        self.moments.get(g.checked_sub(top)?).copied()
    }

    /// Every level's texels, concatenated largest first (at `plan::fast::level_offsets`
    /// of [`SourcePyramid::sizes`]).
    #[must_use]
    pub fn all(&self) -> &SourceSet {
        &self.all
    }

    /// A copy of level `i`'s texels (largest first; for a kernel that reads one
    /// whole level, such as the Charlie prefilter).
    #[must_use]
    pub fn level(&self, i: usize) -> SourceSet {
        let offsets = crate::plan::tiles::level_offsets(&self.sizes);
        let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
        SourceSet {
            size: self.sizes[i],
            dir: self.all.dir.each_ref().map(|v| v[a..b].to_vec()),
            weighted: self.all.weighted.each_ref().map(|v| v[a..b].to_vec()),
            omega: self.all.omega[a..b].to_vec(),
            spread: Vec::new(),
        }
    }

    /// The face sizes of the levels, largest first.
    #[must_use]
    pub fn sizes(&self) -> &[u32] {
        &self.sizes
    }

    /// The pyramid's solid-angle-weighted mean luminance, over its top level (the sparse
    /// set not in it), computed once: what `plan::certify` calls a bright term against.
    #[must_use]
    pub fn mean_luminance(&self) -> f64 {
        self.mean
    }

    /// The least luminance of a texel of the coarsest level (face 8, ~11 deg): the
    /// value a prefiltered texel is taken to have at least, against which the sparse
    /// clusters at its horizon are held (`plan::sparse::SparseTree::tile_runs`). The
    /// sparse set is not in it, so it only errs low (stricter).
    #[must_use]
    pub fn floor_luminance(&self) -> f64 {
        let offsets = crate::plan::tiles::level_offsets(&self.sizes);
        let Some(last) = self.sizes.len().checked_sub(1) else {
            return 0.0;
        };
        (offsets[last] as usize..offsets[last + 1] as usize)
            .map(|g| {
                (0..3)
                    .map(|c| LUMINANCE[c] * f64::from(self.all.weighted[c][g]))
                    .sum::<f64>()
                    / f64::from(self.all.omega[g])
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.0)
    }
}

/// One 2 x 2 merge of a cube, weighted by the exact texel solid angles (the box filter
/// of the same probe over the larger texels). The solid angles are the same on every
/// face: one table of the face's area integral at the (n + 1)^2 texel corners, each
/// texel the same four-term difference as [`cube_texel_solid_angle`] (same values,
/// bit for bit), and the output rows side by side.
fn merge_2x2(c: &Cubemap) -> Cubemap {
    let (n, m) = (c.size, c.size / 2);
    let n1 = n as usize + 1;
    let coord = |k: usize| 2.0 * k as f64 / f64::from(n) - 1.0;
    let nodes: Vec<f64> = (0..n1 * n1)
        .into_par_iter()
        .map(|k| face_area_integral(coord(k % n1), coord(k / n1)))
        .collect();
    let omega = |i: u32, j: u32| {
        let (i, j) = (i as usize, j as usize);
        let f = |a: usize, b: usize| nodes[b * n1 + a];
        f(i + 1, j + 1) - f(i, j + 1) - f(i + 1, j) + f(i, j)
    };
    Cubemap::from_rows(m, |face, j, texels| {
        for (i, texel) in (0..m).zip(texels.iter_mut()) {
            let mut rad = [0.0f64; 3];
            let mut total = 0.0;
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (ii, jj) = (2 * i + di, 2 * j + dj);
                let w = omega(ii, jj);
                let t = c.get(face, ii, jj);
                for ch in 0..3 {
                    rad[ch] += f64::from(t[ch]) * w;
                }
                total += w;
            }
            *texel = rad.map(|v| (v / total) as f32);
        }
    })
}

/// Which probe texels are summed exactly, at the probe's resolution, instead of in the
/// box-filtered pyramid (decided once for every backend).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrightRule {
    /// Texels brighter than this many times the probe's mean luminance ...
    pub ratio: f64,
    /// ... at most this many (the brightest).
    pub max_texels: usize,
    /// How each of them is sampled.
    pub split: SplitRule,
}

/// Most parts per side a sparse texel is split into.
pub const MAX_SPLIT: u32 = 8;

/// Most samples the sparse set holds (28 bytes each): past it the splits are capped,
/// the largest first.
pub const MAX_SPARSE_SAMPLES: usize = 1 << 20;

/// How a sparse texel becomes samples: split into s x s parts of exact solid angle, each
/// at its centroid, with s the fewest (up to [`MAX_SPLIT`]) for which the midpoint rule
/// holds `tolerance` of the texel's own contribution against the narrowest lobe it is
/// summed against (`math::cell::midpoint_bound`). A texel's point sample at its centre
/// is what a bright texel as wide as a fifth of a lobe cannot afford: on a 512 x 256
/// probe that alone put a polar sun's mip 1 at 0.65 %.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitRule {
    /// The narrowest lobe's curvature bound.
    pub curvature: Curvature,
    /// The midpoint rule's tolerance, a fraction of each texel's contribution (0: one
    /// sample per texel, at its centroid).
    pub tolerance: f64,
}

impl SplitRule {
    /// The rule for lobes of GGX `alpha` and wider, at `tolerance`.
    #[must_use]
    pub fn new(alpha: f64, tolerance: f64) -> Self {
        SplitRule {
            curvature: ggx_curvature(alpha),
            tolerance,
        }
    }

    /// One sample per texel, at its centroid.
    pub const WHOLE: SplitRule = SplitRule {
        curvature: Curvature {
            curvature: 0.0,
            slope: 0.0,
        },
        tolerance: 0.0,
    };

    pub(crate) fn split(&self, part: impl Fn(u32, u32, u32) -> Cell) -> u32 {
        split_for(self.tolerance, MAX_SPLIT, &self.curvature, part)
    }
}

/// The largest split every texel may take so that the samples fit
/// [`MAX_SPARSE_SAMPLES`] (the splits as wanted when they fit).
pub(crate) fn split_cap(splits: &[u32]) -> u32 {
    let total = |cap: u32| -> usize { splits.iter().map(|&s| (s.min(cap) as usize).pow(2)).sum() };
    let mut cap = MAX_SPLIT;
    while cap > 1 && total(cap) > MAX_SPARSE_SAMPLES {
        cap -= 1;
    }
    cap
}

/// The texels above `rule.ratio` times the mean luminance `mean`, at most
/// `rule.max_texels`, brightest first and ties by index (so the set never depends on
/// sort stability or the thread count), from per-row lists of (luminance, index).
pub(crate) fn brightest(mut bright: Vec<(f64, usize)>, rule: &BrightRule) -> Vec<usize> {
    bright.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    bright.truncate(rule.max_texels);
    bright.into_iter().map(|(_, k)| k).collect()
}

/// The probe's solid-angle-weighted mean luminance (`LUMINANCE`): rows side by side,
/// each summed in order and the row sums added in row order, so it does not depend on
/// the thread count; for_each matches the storage kind once per row
/// (`TexelIter::fold`), not per texel.
#[must_use]
pub fn mean_luminance(probe: &Equirect) -> f64 {
    let (w, h) = (probe.width, probe.height);
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let rows: Vec<f64> = (0..h)
        .into_par_iter()
        .map(|y| {
            let start = (y * w) as usize;
            let mut sum = 0.0;
            probe
                .texels_in(start..start + w as usize)
                .for_each(|t| sum += lum(t));
            sum * equirect_texel_solid_angle(y, w, h)
        })
        .collect();
    rows.iter().sum::<f64>() / (4.0 * std::f64::consts::PI)
}

/// Picks the brightest texels (luminance above `rule.ratio` times the probe's
/// solid-angle-weighted mean, at most `rule.max_texels` of them): returns a mask of
/// them over the probe (for the source, where they count as black) and the sparse set
/// itself, each texel split by `rule.split`.
#[must_use]
pub fn split_sun(probe: &Equirect, rule: &BrightRule) -> (Vec<bool>, SourceSet) {
    let (w, h) = (probe.width, probe.height);
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let mean = mean_luminance(probe);
    let threshold = rule.ratio * mean;
    let bright: Vec<(f64, usize)> = (0..h)
        .into_par_iter()
        .flat_map_iter(|y| {
            let start = (y * w) as usize;
            let mut found = Vec::new();
            probe
                .texels_in(start..start + w as usize)
                .enumerate()
                .for_each(|(x, t)| {
                    let l = lum(t);
                    if l > threshold && l > 0.0 {
                        found.push((l, start + x));
                    }
                });
            found
        })
        .collect();
    let bright = brightest(bright, rule);
    // The split and the parts' centroids depend on the row alone (a part's centroid
    // is at its own phi centre, by symmetry): one entry per row that holds a texel.
    let mut row_ids: Vec<u32> = bright.iter().map(|&k| k as u32 / w).collect();
    row_ids.sort_unstable();
    row_ids.dedup();
    let row_split: Vec<u32> = row_ids
        .par_iter()
        .map(|&y| {
            rule.split
                .split(|s, a, b| equirect_cell(0, y, w, h, s, a, b))
        })
        .collect();
    let split_of = |y: u32| row_split[row_ids.binary_search(&y).unwrap_or(0)];
    let splits: Vec<u32> = bright.iter().map(|&k| split_of(k as u32 / w)).collect();
    let cap = split_cap(&splits);
    let parts: Vec<Vec<PartRow>> = row_ids
        .par_iter()
        .zip(&row_split)
        .map(|(&y, &s)| equirect_part_rows(y, w, h, s.min(cap)))
        .collect();
    let mut mask = vec![false; probe.len()];
    let mut sun = SourceSet::default();
    for &k in &bright {
        let (x, y) = (k as u32 % w, k as u32 / w);
        mask[k] = true;
        let radiance = probe.texel(k).map(f64::from);
        let rows = &parts[row_ids.binary_search(&y).unwrap_or(0)];
        for (dir, omega, m2) in equirect_parts(x, w, rows) {
            sun.push_cell(dir, radiance, omega, m2);
        }
    }
    (mask, sun)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cell::equirect_cell;

    /// A cell's mean of max(R.l, 0), by 400 x 400 midpoints of equal solid angle in
    /// (phi, cos theta).
    fn clamp_mean(x: u32, y: u32, w: u32, h: u32, r: DVec3) -> f64 {
        let n = 400;
        let (p0, p1) = (
            std::f64::consts::TAU * (f64::from(x) / f64::from(w) - 0.5),
            std::f64::consts::TAU * (f64::from(x + 1) / f64::from(w) - 0.5),
        );
        let (z0, z1) = (
            (std::f64::consts::PI * f64::from(y) / f64::from(h)).cos(),
            (std::f64::consts::PI * f64::from(y + 1) / f64::from(h)).cos(),
        );
        let mut sum = 0.0;
        for b in 0..n {
            let z = z0 + (z1 - z0) * (f64::from(b) + 0.5) / f64::from(n);
            let st = (1.0 - z * z).max(0.0).sqrt();
            for a in 0..n {
                let p = p0 + (p1 - p0) * (f64::from(a) + 0.5) / f64::from(n);
                sum += r.dot(DVec3::new(st * p.cos(), z, st * p.sin())).max(0.0);
            }
        }
        sum / f64::from(n * n)
    }

    /// Where R's horizon crosses a texel, the ramp takes the clamp's mean over it to 0.35
    /// of the point sample's worst error on texels off the poles (up to 2.3 : 1), and
    /// to 0.6 of it on the polar wedges (whose spread is far from isotropic), over every
    /// orientation and offset of the horizon through them. Planted: the ramp as the
    /// plain clamp gives 1.
    #[test]
    fn the_horizon_ramp_takes_the_clamp_as_the_texels_mean() {
        let (w, h) = (64, 32);
        for (cells, share) in [
            (&[(9, 16), (20, 7), (50, 4)][..], 0.35),
            (&[(3, 0), (40, 31), (33, 1)][..], 0.6),
        ] {
            let (mut ramp_worst, mut point_worst) = (0.0f64, 0.0f64);
            for &(x, y) in cells {
                let cell = equirect_cell(x, y, w, h, 1, 0, 0);
                let (e1, e2) = cell.dir.any_orthonormal_pair();
                for turn in 0..8 {
                    let t = f64::from(turn) * std::f64::consts::PI / 8.0;
                    let side = e1 * t.cos() + e2 * t.sin();
                    for k in -4..=4 {
                        let mu = f64::from(k) * 0.25 * cell.reach;
                        let r = (side * (1.0 - mu * mu).sqrt() + cell.dir * mu).normalize();
                        let exact = clamp_mean(x, y, w, h, r);
                        let e2 = 1.5 * cell.m2 * (1.0 - mu * mu);
                        let ramp = f64::from(horizon_ramp(mu as f32, e2 as f32));
                        ramp_worst = ramp_worst.max((ramp - exact).abs() / cell.reach);
                        point_worst = point_worst.max((mu.max(0.0) - exact).abs() / cell.reach);
                    }
                }
            }
            assert!(
            ramp_worst < share * point_worst,
            "{cells:?}: ramp {ramp_worst} against the point's {point_worst} (of the texel's reach)"
        );
        }
    }
}

//! The sweep of the knobs that trade time for error, the brute-force reference every
//! point is measured against, and the Pareto front the presets are chosen from.
//!
//! The reference is evaluated at a fixed, stratified subset of texels of every mip (a
//! regular grid of at most `GRID` x `GRID` texels per face), which estimates the whole
//! cube's rel-RMSE and p99 at a fraction of the cost; level 0 is checked against the
//! area resample at [`AreaRule::FINE`] (16 chords per texel edge).

use crate::backend::cpu::reference;
use crate::bake::compute::BakeProducts;
use crate::compare::{sampled_error, CubeError};
use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::fast::{AreaRule, FastKnobs, Preset};
use crate::plan::specular::SpecularPlan;
use crate::texture::Equirect;

/// Texels per face side of the reference's sample grid.
pub const GRID: u32 = 24;

/// Bump when the reference's definition changes (invalidates cached references).
pub const REFERENCE_VERSION: u32 = 3;

/// One point of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// Short name ("default", "per-lobe=2", ...).
    pub name: String,
    /// The knobs.
    pub knobs: FastKnobs,
    /// The preset it is, if it is one.
    pub preset: Option<Preset>,
}

/// The sweep: every preset, then one knob at a time around the default, then a few
/// combinations towards both ends of the front. `quick` keeps the presets only.
/// Points whose knobs give the same plan (e.g. per-lobe 2 and 3 when the near floor
/// decides) are measured separately; their spread shows the timing noise.
#[must_use]
pub fn sweep(quick: bool) -> Vec<SweepPoint> {
    let mut points: Vec<SweepPoint> = Preset::ALL
        .iter()
        .map(|&p| SweepPoint {
            name: p.name().into(),
            knobs: p.knobs(),
            preset: Some(p),
        })
        .collect();
    if quick {
        return points;
    }
    let d = Preset::Default.knobs();
    let mut add = |name: String, knobs: FastKnobs| {
        if !points.iter().any(|p| p.knobs == knobs) {
            points.push(SweepPoint {
                name,
                knobs,
                preset: None,
            });
        }
    };
    // One knob at a time around the default.
    for v in [2.0, 3.0, 6.0, 8.0] {
        add(format!("per-lobe={v}"), FastKnobs { per_lobe: v, ..d });
    }
    for v in [2.0, 3.0, 4.0, 6.0] {
        add(format!("cone={v}"), FastKnobs { cone_lobes: v, ..d });
    }
    for v in [2, 8] {
        add(format!("far-ratio={v}"), FastKnobs { far_ratio: v, ..d });
    }
    for v in [0.0, 8.0, 128.0] {
        add(format!("sun-ratio={v}"), FastKnobs { sun_ratio: v, ..d });
    }
    for v in [0.0, 1.0] {
        add(
            format!("min-near={v}"),
            FastKnobs {
                min_near_ratio: v,
                ..d
            },
        );
    }
    for v in [2, 4] {
        add(format!("segments={v}"), FastKnobs { segments: v, ..d });
    }
    for v in [0.0, 1e-4, 4e-3, 1.6e-2] {
        add(format!("aggregate={v}"), FastKnobs { aggregate: v, ..d });
    }
    // Combinations towards both ends of the front.
    for (name, per_lobe, cone_lobes, far_ratio, min_near_ratio, segments) in [
        ("lean", 2.0, 2.0, 8, 0.5, 1),
        ("lean-2", 3.0, 2.0, 8, 0.5, 2),
        ("mid", 3.0, 3.0, 4, 0.5, 2),
        ("rich", 8.0, 6.0, 2, 1.0, 4),
        // With the far rings (a coarser level per doubling of the distance), a thinner
        // cone or a first ring at half the near resolution.
        ("ring-2", 4.0, 2.0, 2, 0.5, 1),
        ("lean-3", 3.0, 2.0, 4, 0.5, 1),
        ("thin", 3.0, 3.0, 4, 0.25, 1),
        ("thin-2", 2.0, 3.0, 2, 0.25, 1),
    ] {
        add(
            name.into(),
            FastKnobs {
                per_lobe,
                cone_lobes,
                far_ratio,
                min_near_ratio,
                segments,
                ..d
            },
        );
    }
    points
}

/// The reference's sample texels of a cube of face size `size`.
#[must_use]
pub fn sample_texels(size: u32) -> Vec<(CubeFace, u32, u32)> {
    let g = GRID.min(size);
    let at = |k: u32| ((2 * k + 1) * size) / (2 * g);
    CubeFace::ALL
        .iter()
        .flat_map(|&f| (0..g).flat_map(move |j| (0..g).map(move |i| (f, at(i), at(j)))))
        .collect()
}

/// Most texels of a mip's bright stratum (every k-th beyond, in index order).
pub const BRIGHT_MAX: usize = 1500;

/// The bright stratum of a mip of face `size` whose lobe reaches `radius` radians: every
/// texel within `radius` (at least two texels) of a probe texel brighter than the sparse
/// threshold, where a regular grid rarely lands and all of a sun's error is; at most
/// [`BRIGHT_MAX`] of them.
#[must_use]
pub fn bright_texels(bright: &[glam::DVec3], size: u32, radius: f64) -> Vec<(CubeFace, u32, u32)> {
    if bright.is_empty() {
        return Vec::new();
    }
    let texel = std::f64::consts::FRAC_PI_2 / f64::from(size);
    let cos_r = radius.max(2.0 * texel).min(std::f64::consts::PI).cos();
    let all: Vec<(CubeFace, u32, u32)> = CubeFace::ALL
        .iter()
        .flat_map(|&f| (0..size).flat_map(move |j| (0..size).map(move |i| (f, i, j))))
        .filter(|&(f, i, j)| {
            let d = cube_texel_direction(f, i, j, size);
            bright.iter().any(|b| b.dot(d) >= cos_r)
        })
        .collect();
    let step = all.len().div_ceil(BRIGHT_MAX).max(1);
    all.into_iter().step_by(step).collect()
}

/// Directions of the probe's bright texels (the default preset's sparse set).
#[must_use]
pub fn bright_directions(probe: &Equirect, plan: &SpecularPlan) -> Vec<glam::DVec3> {
    let fast = crate::plan::fast::FastPlan::new(plan, Preset::Default);
    let (mask, _) = crate::plan::source::split_sun(probe, &fast.bright);
    mask.iter()
        .enumerate()
        .filter(|(_, &b)| b)
        .map(|(k, _)| {
            let (x, y) = (k as u32 % probe.width, k as u32 / probe.width);
            crate::math::direction::equirect_texel_direction(x, y, probe.width, probe.height)
        })
        .collect()
}

/// A mip's lobe radius for the bright stratum: the fast path's cone (3 lobe radii of
/// 2 alpha) for mips >= 1, none (two texels) for level 0.
fn lobe_radius(alpha: f64, level: usize) -> f64 {
    if level == 0 {
        0.0
    } else {
        6.0 * alpha
    }
}

/// A mip's bright stratum: its texels (face index, i, j) and their reference values.
pub type Stratum = (Vec<(usize, u32, u32)>, Vec<[f64; 3]>);

/// The reference values of a probe for a plan, at [`sample_texels`] and at each mip's
/// [`bright_texels`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceValues {
    /// Per specular mip, level 0 first.
    pub specular: Vec<Vec<[f64; 3]>>,
    /// Per specular mip, the bright stratum's texels and values.
    pub bright: Vec<Stratum>,
    /// The irradiance cube.
    pub irradiance: Vec<[f64; 3]>,
    /// SH9 by an independent quadrature (8 x 8 sub-samples per probe texel).
    pub sh9: Vec<[f64; 3]>,
}

/// Computes the reference (minutes for a 1024 x 512 probe; cache it).
#[must_use]
pub fn reference_values(
    probe: &Equirect,
    plan: &SpecularPlan,
    irradiance_size: u32,
) -> ReferenceValues {
    let dirs = |size: u32| -> Vec<glam::DVec3> {
        sample_texels(size)
            .iter()
            .map(|&(f, i, j)| cube_texel_direction(f, i, j, size))
            .collect()
    };
    let lights = bright_directions(probe, plan);
    let fast = crate::plan::fast::FastPlan::new(plan, Preset::Default);
    let (mask, _) = crate::plan::source::split_sun(probe, &fast.bright);
    let mut specular = Vec::new();
    let mut bright = Vec::new();
    for (m, level) in plan.levels.iter().enumerate() {
        let stratum = bright_texels(&lights, level.size, lobe_radius(level.alpha, m));
        let at = |texels: &[(CubeFace, u32, u32)], cube: &crate::texture::Cubemap| {
            texels
                .iter()
                .map(|&(f, i, j)| cube.get(f, i, j).map(f64::from))
                .collect::<Vec<_>>()
        };
        let values = if m == 0 {
            // 16 chords everywhere, and the refined rules near the bright texels.
            let (cube, _) =
                reference::area_resample_masked(probe, level.size, Some(&mask), AreaRule::FINE);
            specular.push(at(&sample_texels(level.size), &cube));
            at(&stratum, &cube)
        } else {
            specular.push(reference::specular_at(probe, level, &dirs(level.size)));
            let d: Vec<glam::DVec3> = stratum
                .iter()
                .map(|&(f, i, j)| cube_texel_direction(f, i, j, level.size))
                .collect();
            reference::specular_at(probe, level, &d)
        };
        bright.push((
            stratum.iter().map(|&(f, i, j)| (f.index(), i, j)).collect(),
            values,
        ));
    }
    ReferenceValues {
        specular,
        bright,
        irradiance: reference::irradiance_at(probe, &dirs(irradiance_size)),
        sh9: reference::sh9_midpoint(probe, 8).to_vec(),
    }
}

/// A point's errors against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Errors {
    /// Per specular mip.
    pub specular: Vec<CubeError>,
    /// Per specular mip, on its bright stratum (`None` without bright texels).
    pub bright: Vec<Option<CubeError>>,
    /// The irradiance cube.
    pub irradiance: CubeError,
    /// Largest |c - c_ref| over SH9 coefficients and channels, relative to |c0|.
    pub sh9_rel: f64,
}

impl Errors {
    /// The worst specular rel-RMSE over the mips.
    #[must_use]
    pub fn worst_specular(&self) -> f64 {
        self.specular.iter().map(|e| e.rel_rmse).fold(0.0, f64::max)
    }

    /// The worst specular rel-RMSE over the mips' bright strata (0 without any).
    #[must_use]
    pub fn worst_bright(&self) -> f64 {
        self.bright
            .iter()
            .flatten()
            .map(|e| e.rel_rmse)
            .fold(0.0, f64::max)
    }
}

/// The errors of a bake's products.
#[must_use]
pub fn errors(p: &BakeProducts, want: &ReferenceValues) -> Errors {
    let specular = p
        .specular
        .iter()
        .zip(&want.specular)
        .map(|(cube, w)| sampled_error(cube, &sample_texels(cube.size), w))
        .collect();
    let bright = p
        .specular
        .iter()
        .zip(&want.bright)
        .map(|(cube, (texels, w))| {
            let at: Vec<(CubeFace, u32, u32)> = texels
                .iter()
                .map(|&(f, i, j)| (CubeFace::ALL[f % 6], i, j))
                .collect();
            (!at.is_empty()).then(|| sampled_error(cube, &at, w))
        })
        .collect();
    let irradiance = p.irradiance.as_ref().map_or(
        CubeError {
            rel_rmse: f64::NAN,
            p99_rel: f64::NAN,
            max_ratio: f64::NAN,
            max_rel: f64::NAN,
        },
        |c| sampled_error(c, &sample_texels(c.size), &want.irradiance),
    );
    let sh9_rel = p.sh9.map_or(f64::NAN, |sh| {
        let scale = (0..3)
            .map(|c| want.sh9[0][c].abs())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        sh.iter()
            .zip(&want.sh9)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0, f64::max)
            / scale
    });
    Errors {
        specular,
        bright,
        irradiance,
        sh9_rel,
    }
}

/// Median of `v` (mean of the middle two for an even count); NaN when empty.
#[must_use]
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// Indices of the points (time, error) on the Pareto front (no other point is both
/// faster and more accurate), fastest first.
#[must_use]
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// The knee of a front (indices into `points`, fastest first): the point farthest from
/// the chord between its ends in (log time, log error).
#[must_use]
pub fn knee(points: &[(f64, f64)], front: &[usize]) -> Option<usize> {
    let (first, last) = (*front.first()?, *front.last()?);
    let p = |i: usize| (points[i].0.ln(), points[i].1.max(1e-12).ln());
    let (a, b) = (p(first), p(last));
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt().max(1e-12);
    front.iter().copied().max_by(|&i, &j| {
        let d = |k: usize| {
            let q = p(k);
            ((q.0 - a.0) * dy - (q.1 - a.1) * dx).abs() / len
        };
        d(i).total_cmp(&d(j))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bright_stratum_sees_what_the_grid_misses() {
        // A sun texel's error: invisible to the 24 x 24 grid of a 256 face (the grid
        // lands on ~1 texel in 110), seen by the bright stratum.
        let size = 256;
        let sun = glam::DVec3::new(0.31, 0.52, -0.79).normalize();
        let stratum = bright_texels(&[sun], size, 0.0);
        let (f, i, j) = crate::math::direction::direction_to_cube_texel(sun, size);
        assert!(stratum.contains(&(f, i, j)), "the sun's own texel");
        assert!(
            stratum.len() >= 9 && stratum.len() <= 64,
            "{}",
            stratum.len()
        );
        let mut got = crate::texture::Cubemap::new(size);
        for t in &mut got.texels {
            *t = [1.0; 3];
        }
        let grid = sample_texels(size);
        let want_grid = vec![[1.0; 3]; grid.len()];
        let want_bright = vec![[1.0; 3]; stratum.len()];
        let k = got.index(f, i, j);
        got.texels[k] = [2.0; 3]; // planted: 100 % off at the sun
        assert!(!grid.contains(&(f, i, j)));
        assert_eq!(sampled_error(&got, &grid, &want_grid).rel_rmse, 0.0);
        assert!(sampled_error(&got, &stratum, &want_bright).rel_rmse > 0.05);
        // The lobe of a rough mip reaches further: more texels, capped.
        let wide = bright_texels(&[sun], 128, lobe_radius(0.25, 1));
        assert!(
            wide.len() > 100 && wide.len() <= BRIGHT_MAX,
            "{}",
            wide.len()
        );
    }

    #[test]
    fn front_and_knee() {
        let pts = [(1.0, 1.0), (2.0, 0.1), (4.0, 0.05), (3.0, 0.5), (8.0, 0.04)];
        assert_eq!(pareto_front(&pts), vec![0, 1, 2, 4]);
        assert_eq!(knee(&pts, &pareto_front(&pts)), Some(1));
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn sample_grid_is_stratified_and_in_range() {
        for n in [1, 8, 24, 128, 1000] {
            let t = sample_texels(n);
            assert_eq!(t.len() as u32, 6 * GRID.min(n).pow(2));
            assert!(t.iter().all(|&(_, i, j)| i < n && j < n));
        }
    }
}

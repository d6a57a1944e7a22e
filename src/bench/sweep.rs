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
pub const REFERENCE_VERSION: u32 = 2;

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
    for v in [2.0, 4.0, 6.0] {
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
    // Combinations towards both ends of the front.
    for (name, per_lobe, cone_lobes, far_ratio, min_near_ratio, segments) in [
        ("lean", 2.0, 2.0, 8, 0.5, 1),
        ("lean-2", 3.0, 2.0, 8, 0.5, 2),
        ("mid", 3.0, 3.0, 4, 0.5, 2),
        ("rich", 8.0, 6.0, 2, 1.0, 4),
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

/// The reference values of a probe for a plan, at [`sample_texels`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceValues {
    /// Per specular mip, level 0 first.
    pub specular: Vec<Vec<[f64; 3]>>,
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
    let mut specular = Vec::new();
    for (m, level) in plan.levels.iter().enumerate() {
        if m == 0 {
            let (cube, _) =
                reference::area_resample_masked(probe, level.size, None, AreaRule::FINE);
            specular.push(
                sample_texels(level.size)
                    .iter()
                    .map(|&(f, i, j)| cube.get(f, i, j).map(f64::from))
                    .collect(),
            );
        } else {
            specular.push(reference::specular_at(probe, level, &dirs(level.size)));
        }
    }
    ReferenceValues {
        specular,
        irradiance: reference::irradiance_at(probe, &dirs(irradiance_size)),
        sh9: reference::sh9_midpoint(probe, 8).to_vec(),
    }
}

/// A point's errors against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Errors {
    /// Per specular mip.
    pub specular: Vec<CubeError>,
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
    let irradiance = p.irradiance.as_ref().map_or(
        CubeError {
            rel_rmse: f64::NAN,
            p99_rel: f64::NAN,
            max_ratio: f64::NAN,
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

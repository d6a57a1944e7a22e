//! The fast path's plan: per specular mip, which source resolutions are summed where,
//! and the sparse set of bright texels integrated exactly. Decided once, here, for every
//! backend.
//!
//! Each mip's GGX kernel D(h) max(R.l, 0) is summed over a box-filtered source cube,
//! split in two by a cone around R: inside the cone (the lobe and its near tail) at a
//! fine resolution, `near_size`, whose texels are a fraction of the lobe wide; outside
//! (the far tail, which varies slowly) at a coarse resolution, `far_size`. The split is
//! made per coarse texel (by its centre), so the two parts tile the sphere exactly.
//! The brightest probe texels (a sun) are taken out of the source and summed exactly at
//! the probe's own resolution, so no firefly or lost energy comes from them.

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::specular::SpecularPlan;
use rayon::prelude::*;

/// How level 0's box (area) resample integrates the probe over a cube texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AreaRule {
    /// Points per texel edge of the footprint polygon (0: sub-cells everywhere). The
    /// texel's edges are great-circle arcs; in (phi, z) they are curves, followed by
    /// this many chords each, so the area error is O(edge^3 / segments^2).
    pub segments: u32,
    /// Sub-cells per probe texel width, where the polygon is not used (within ~5.7 deg
    /// of a pole, where phi degenerates): each sub-cell looks the probe up at its centre.
    pub density: u32,
}

impl AreaRule {
    /// The fast path's default and `--quality reference`'s level 0.
    pub const DEFAULT: AreaRule = AreaRule {
        segments: 2,
        density: 4,
    };
    /// The bench's reference for level 0.
    pub const FINE: AreaRule = AreaRule {
        segments: 16,
        density: 16,
    };
}

/// A fast-path preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// Coarser sources.
    Draft,
    /// The default.
    Default,
    /// Finer sources.
    High,
}

/// The knobs that trade time for error (swept by `iblbake bench`; the presets are points
/// on its measured Pareto front, `docs/bench/`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastKnobs {
    /// Source texels per lobe radius inside the cone (the near source resolution; the
    /// analogue of a sampler's sample count and LOD bias).
    pub per_lobe: f64,
    /// Cone radius in lobe radii (how much of the tail is summed at the fine resolution).
    pub cone_lobes: f64,
    /// Near / far source face size ratio (a power of two).
    pub far_ratio: u32,
    /// Texels brighter than this many times the mean luminance are summed exactly
    /// (the analogue of filtered importance sampling's firefly control; 0 turns it off).
    pub sun_ratio: f64,
    /// The near source is at least this fraction of the mip's own face size (0: no
    /// floor); the rougher mips' error is set by their source's texel size.
    pub min_near_ratio: f64,
    /// Level 0's area resample: chords per texel edge of the footprint polygon.
    pub segments: u32,
    /// Level 0's area resample near the poles: sub-cells per probe texel width.
    pub density: u32,
}

impl std::fmt::Display for FastKnobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "per-lobe={} cone={} far-ratio={} sun-ratio={} min-near={} segments={} density={}",
            self.per_lobe,
            self.cone_lobes,
            self.far_ratio,
            self.sun_ratio,
            self.min_near_ratio,
            self.segments,
            self.density
        )
    }
}

impl Preset {
    /// Every preset, fastest first.
    pub const ALL: [Preset; 3] = [Preset::Draft, Preset::Default, Preset::High];

    /// The preset's knobs.
    #[must_use]
    pub fn knobs(self) -> FastKnobs {
        // Chosen from the measured front (docs/bench/2026-12-13-2cpu-x86_64-sweep): draft
        // is its fast end, default its knee (the point "segments=1": as accurate as any
        // point up to 1.3 s, 0.73 s), high its accurate end (the point "min-near=1": the
        // lowest error measured, at 40 % of the time of the previous high preset).
        let (per_lobe, cone_lobes, far_ratio, min_near_ratio, segments) = match self {
            Preset::Draft => (2.0, 2.0, 8, 0.0, 1),
            Preset::Default => (4.0, 3.0, 4, 0.5, 1),
            Preset::High => (4.0, 3.0, 4, 1.0, 2),
        };
        FastKnobs {
            per_lobe,
            cone_lobes,
            far_ratio,
            sun_ratio: 32.0,
            min_near_ratio,
            segments,
            density: AreaRule::DEFAULT.density,
        }
    }

    /// Name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Preset::Draft => "draft",
            Preset::Default => "default",
            Preset::High => "high",
        }
    }
}

/// How one mip >= 1 is summed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastLevel {
    /// Source face size inside the cone.
    pub near_size: u32,
    /// Source face size outside it (divides `near_size`).
    pub far_size: u32,
    /// cos of the cone's radius (-1: everything is near).
    pub cone_cos: f64,
    /// The cone's radius (radians; >= pi/2 when everything is near).
    pub cone: f64,
}

/// The smallest source face any level sums.
pub const MIN_SOURCE: u32 = 16;

/// Output tiles are `TILE` x `TILE` texels (a whole face when smaller): one GPU workgroup,
/// one CPU task, one near/far split.
pub const TILE: u32 = 8;

/// Index of texel (`face`, `i`, `j`) in a source level of face size `n`: face-major, Morton
/// (Z) order within a face, so the `f` x `f` children of a coarser texel are the `f * f`
/// consecutive entries from `f * f *` (its own in-face index).
#[must_use]
pub fn source_index(face: usize, i: u32, j: u32, n: u32) -> usize {
    let spread = |v: u32| {
        let mut x = u64::from(v) & 0xffff;
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    face * (n as usize) * (n as usize) + (spread(i) | (spread(j) << 1)) as usize
}

/// The maximal runs [start, end) of consecutive values in a sorted index list (a tile's
/// near set: in the Morton layout each run's children are one contiguous range).
#[must_use]
pub fn index_runs(sorted: &[u32]) -> Vec<[u32; 2]> {
    let mut runs: Vec<[u32; 2]> = Vec::new();
    for &c in sorted {
        match runs.last_mut() {
            Some(r) if r[1] == c => r[1] = c + 1,
            _ => runs.push([c, c + 1]),
        }
    }
    runs
}

/// Number of output tiles per face side of a level of face size `size`.
#[must_use]
pub fn tiles_per_side(size: u32) -> u32 {
    size.div_ceil(TILE.min(size))
}

impl FastLevel {
    /// The near sets of every output tile of a level of face size `size`, tiles in
    /// (face, row, column) order. A tile's near set is the far-level texels (by
    /// [`source_index`], sorted) whose centre lies within the cone widened by the tile's
    /// own angular radius, so every texel of the tile has its whole cone near; the rest is
    /// far. All texels of a tile share the split, so near and far tile the sphere exactly
    /// for each of them.
    #[must_use]
    pub fn tile_near_sets(&self, size: u32) -> Vec<Vec<u32>> {
        let nf = self.far_size;
        let count = 6 * nf * nf;
        let per_side = tiles_per_side(size);
        let t = TILE.min(size);
        let mut far_dirs = vec![glam::DVec3::ZERO; count as usize];
        for f in CubeFace::ALL {
            for j in 0..nf {
                for i in 0..nf {
                    far_dirs[source_index(f.index(), i, j, nf)] = cube_texel_direction(f, i, j, nf);
                }
            }
        }
        let n = f64::from(size);
        let coord = |k: u32| 2.0 * f64::from(k.min(size)) / n - 1.0;
        (0..6 * per_side * per_side)
            .into_par_iter()
            .map(|k| {
                if self.cone_cos <= -1.0 {
                    return (0..count).collect();
                }
                let face = CubeFace::ALL[(k / (per_side * per_side)) as usize];
                let (ti, tj) = (k % per_side, (k / per_side) % per_side);
                let (a0, a1) = (coord(ti * t), coord(ti * t + t));
                let (b0, b1) = (coord(tj * t), coord(tj * t + t));
                let centre = face.direction(0.5 * (a0 + a1), 0.5 * (b0 + b1)).normalize();
                let radius = [(a0, b0), (a1, b0), (a0, b1), (a1, b1)]
                    .iter()
                    .map(|&(a, b)| {
                        centre
                            .dot(face.direction(a, b).normalize())
                            .clamp(-1.0, 1.0)
                            .acos()
                    })
                    .fold(0.0, f64::max);
                let reach = self.cone + radius;
                if reach >= std::f64::consts::PI {
                    return (0..count).collect();
                }
                let cos_reach = reach.cos();
                (0..count)
                    .filter(|&c| centre.dot(far_dirs[c as usize]) >= cos_reach)
                    .collect()
            })
            .collect()
    }
}

/// The fast plan for a specular plan.
#[derive(Clone, Debug, PartialEq)]
pub struct FastPlan {
    /// One entry per specular level (level 0, the area resample, has a placeholder).
    pub levels: Vec<FastLevel>,
    /// Source face size of the irradiance sum.
    pub irradiance_source: u32,
    /// The largest source face any level uses.
    pub source_size: u32,
    /// Texels brighter than this many times the probe's mean luminance go to the
    /// sparse exact set ...
    pub sun_ratio: f64,
    /// ... at most this many (the brightest).
    pub max_sun_texels: usize,
    /// Level 0's area resample.
    pub area: AreaRule,
}

impl FastPlan {
    /// Chooses the sources of every level. The lobe radius of a mip is taken as 2 alpha
    /// in l (the half-vector's 1/25-of-peak angle is ~ 2.2 alpha / 2 for small alpha).
    #[must_use]
    pub fn new(spec: &SpecularPlan, preset: Preset) -> Self {
        Self::with_knobs(spec, preset.knobs())
    }

    /// [`FastPlan::new`] with explicit knobs.
    #[must_use]
    pub fn with_knobs(spec: &SpecularPlan, knobs: FastKnobs) -> Self {
        let FastKnobs {
            per_lobe,
            cone_lobes,
            far_ratio,
            sun_ratio,
            min_near_ratio,
            segments,
            density,
        } = knobs;
        let far_ratio = far_ratio.max(1).next_power_of_two();
        let top = spec.levels[0].size.max(8);
        let levels: Vec<FastLevel> = spec
            .levels
            .iter()
            .map(|l| {
                let lobe = 2.0 * l.alpha.max(1e-4);
                // A cube texel spans ~ (pi/2) / n radians.
                let want = (std::f64::consts::FRAC_PI_2 * per_lobe / lobe).ceil() as u32;
                // At least 16: the roughest mips' error is set by the source's texel size
                // (0.3 % at 8, and 16 costs nothing at those output sizes).
                let floor = (min_near_ratio * f64::from(l.size)).ceil() as u32;
                let near = want
                    .max(floor)
                    .next_power_of_two()
                    .clamp(MIN_SOURCE.min(top), top);
                let cone = cone_lobes * lobe;
                let (cone_cos, far) = if cone >= std::f64::consts::FRAC_PI_2 {
                    (-1.0, near)
                } else {
                    (
                        cone.cos(),
                        (near / far_ratio).max(MIN_SOURCE.min(top)).min(near),
                    )
                };
                FastLevel {
                    near_size: near,
                    far_size: far,
                    cone_cos,
                    cone,
                }
            })
            .collect();
        let source_size = levels
            .iter()
            .skip(1)
            .map(|l| l.near_size)
            .max()
            .unwrap_or(8);
        FastPlan {
            levels,
            irradiance_source: 32.min(top),
            source_size: source_size.max(32.min(top)),
            sun_ratio: if sun_ratio > 0.0 {
                sun_ratio
            } else {
                f64::INFINITY
            },
            max_sun_texels: 4096,
            area: AreaRule {
                segments,
                density: density.max(1),
            },
        }
    }
}

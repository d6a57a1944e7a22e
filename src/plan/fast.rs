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

use crate::plan::source::SourcePyramid;
use crate::plan::sparse::{Lobe, SparseTree};
use crate::plan::specular::{SpecularLevel, SpecularPlan};
// The tile machinery, shared with `plan::sparse` and `plan::charlie`.
pub use crate::plan::tiles::{
    level_offsets, quadtree_runs, size_index, source_index, tiles_per_side, Cut, TileRuns, TILE,
};

/// How level 0's box (area) resample integrates the probe over a cube texel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaRule {
    /// Points per texel edge of the footprint polygon (0: sub-cells everywhere). The
    /// texel's edges are great-circle arcs; in (phi, z) they are curves, followed by
    /// this many chords each, so the area error is O(edge^3 / segments^2).
    pub segments: u32,
    /// Sub-cells per probe texel width with `segments` 0, each looking the probe up at its
    /// centre (an independent method for the tests; within ~5.7 deg of a pole, where the
    /// polygon is not used, a texel is integrated exactly whatever the rule).
    pub density: u32,
    /// A texel is integrated exactly (`math::footprint`) where the cheap rule's error
    /// bound (its misplaced area times the contrast of the texels it covers) exceeds this
    /// fraction of the texel's value.
    pub tolerance: f64,
}

impl AreaRule {
    /// The area the rule's chords misplace in texel (`face`, `i`, `j`), over its solid
    /// angle (from the one-chord table of the face size: k chords misplace 1 / k^2 of it,
    /// each a k-th as long with a k^2-th of the sagitta).
    #[must_use]
    pub fn misplaced(
        &self,
        chords: &crate::math::footprint::ChordErrors,
        face: crate::math::direction::CubeFace,
        i: u32,
        j: u32,
    ) -> f64 {
        let k = f64::from(self.segments.max(1));
        chords.get(face, i, j) / (k * k)
    }

    /// Whether a texel whose cheap rule misplaces `misplaced` of its area, over texels
    /// whose largest channel runs from `lo` to `hi`, is integrated exactly: where that can
    /// move its value (largest channel `value`) by more than the tolerance.
    #[must_use]
    pub fn needs_exact(&self, misplaced: f64, lo: f32, hi: f32, value: f64) -> bool {
        misplaced * f64::from(hi - lo).max(0.0) > self.tolerance * value
    }

    /// The fast path's default and `--quality reference`'s level 0.
    pub const DEFAULT: AreaRule = AreaRule {
        segments: 2,
        density: 4,
        tolerance: 1e-4,
    };
    /// The bench's reference for level 0.
    pub const FINE: AreaRule = AreaRule {
        segments: 16,
        density: 16,
        tolerance: 1e-6,
    };
}

/// Level 0's per-texel tolerance without a bake tolerance (`AreaRule::tolerance`; the
/// default preset's share, `LEVEL0_SHARE` x 0.5 %).
pub const LEVEL0_TOLERANCE: f64 = 1e-3;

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
    /// The near source is at least this fraction of the face size a 256 face's mip of
    /// the same roughness has, 256 / 2^(4 r) (0: no floor); the rougher mips' error is
    /// set by their source's texel size.
    pub min_near_ratio: f64,
    /// Level 0's area resample: chords per texel edge of the footprint polygon.
    pub segments: u32,
    /// Level 0's area resample with `segments` 0: sub-cells per probe texel width.
    pub density: u32,
    /// A cluster of the sparse set is summed as one term where that errs by at most this
    /// fraction of its own contribution (`plan::sparse`; 0: every texel one by one).
    pub aggregate: f64,
    /// Narrow mips of large faces are summed at a smaller face and interpolated
    /// ([`upsample_from`]); off for the accurate end, where the spline's error would be
    /// of the order of the kernel's own. (Not in the `Display` string: it never changes
    /// a face-256 plan.)
    pub interpolate: bool,
    /// The error the bake is held to, a fraction of each texel's value (`--tolerance`;
    /// the presets' 2 %, 0.5 %, 0.1 %): the pyramid's terms are certified against
    /// [`PYRAMID_SHARE`] of it (`plan::certify`), level 0's cheap rule against
    /// [`LEVEL0_SHARE`]. 0: no certificate (the knobs alone).
    pub tolerance: f64,
}

/// The share of the tolerance the pyramid's terms are held to (`plan::certify`); the
/// sparse clusters (`FastKnobs::aggregate`), the sparse texels' own quadrature
/// ([`QUADRATURE_SHARE`]) and the interpolation of narrow mips take a fifth each, so a
/// mip >= 1 sums to the tolerance; level 0, its own mip, takes [`LEVEL0_SHARE`].
pub const PYRAMID_SHARE: f64 = 0.4;

/// The share of the tolerance each sparse texel's point sample is held to: its
/// midpoint rule against the narrowest lobe of mips >= 1 (`math::cell`), the texel split
/// until it holds (`plan::source::SplitRule`).
pub const QUADRATURE_SHARE: f64 = 0.2;

/// The share of the tolerance level 0's cheap rule is held to (`AreaRule::tolerance`).
pub const LEVEL0_SHARE: f64 = 0.2;

impl std::fmt::Display for FastKnobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "per-lobe={} cone={} far-ratio={} sun-ratio={} min-near={} segments={} density={} \
             aggregate={} tolerance={}",
            self.per_lobe,
            self.cone_lobes,
            self.far_ratio,
            self.sun_ratio,
            self.min_near_ratio,
            self.segments,
            self.density,
            self.aggregate,
            self.tolerance
        )
    }
}

impl FastKnobs {
    /// The knobs for `tolerance`: the certificate (`plan::certify`) holds the pyramid's
    /// terms to it, so the first cut only sets the cost of the first pass; it is the
    /// measured front's point for the tolerance's band (docs/bench/2026-12-15-2cpu-x86_64-rings:
    /// draft the fast end, default "cone=2", high "min-near=1" with 2 chords), and the
    /// sparse clusters and level 0 take their shares of it.
    #[must_use]
    pub fn for_tolerance(tolerance: f64) -> FastKnobs {
        let (per_lobe, cone_lobes, far_ratio, min_near_ratio, segments) = if tolerance >= 0.02 {
            (2.0, 2.0, 8, 0.0, 1)
        } else if tolerance >= 0.005 {
            (4.0, 2.0, 4, 0.5, 1)
        } else {
            (4.0, 3.0, 4, 1.0, 2)
        };
        FastKnobs {
            per_lobe,
            cone_lobes,
            far_ratio,
            sun_ratio: 32.0,
            min_near_ratio,
            segments,
            density: AreaRule::DEFAULT.density,
            aggregate: 0.2 * tolerance,
            interpolate: tolerance >= 0.005,
            tolerance,
        }
    }
}

impl Preset {
    /// Every preset, fastest first.
    pub const ALL: [Preset; 3] = [Preset::Draft, Preset::Default, Preset::High];

    /// The preset's tolerance: the error every texel of the bake is held to, as a
    /// fraction of its value.
    #[must_use]
    pub fn tolerance(self) -> f64 {
        match self {
            Preset::Draft => 0.02,
            Preset::Default => 0.005,
            Preset::High => 0.001,
        }
    }

    /// The preset's knobs: its tolerance and the first cut that the certificate refines
    /// ([`FastKnobs::for_tolerance`]).
    #[must_use]
    pub fn knobs(self) -> FastKnobs {
        FastKnobs::for_tolerance(self.tolerance())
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
    /// `Some(n)`: the kernel runs at face `n` (smaller than the mip's) and the mip is
    /// interpolated from it (`Cubemap::upsample_smooth`), where the lobe spans at least
    /// [`UPSAMPLE_TEXELS_PER_LOBE`] texels of face `n`.
    pub upsample_from: Option<u32>,
    /// The sparse clusters' tolerance ([`FastKnobs::aggregate`]).
    pub aggregate: f64,
    /// The pyramid's terms' tolerance (`plan::certify`; 0: none).
    pub tolerance: f64,
}

/// Texels of the kernel's face per lobe (2 alpha) from which a mip is summed at a
/// smaller face and interpolated: the prefiltered radiance varies on the lobe's scale,
/// so 8 texels across it give the Catmull-Rom spline 0.04 % of a sun's peak (a delta
/// source's GGX lobe, 1-D, every sub-texel offset), while each halving of the face
/// quarters the mip's kernel sums. The output size no longer sets a narrow lobe's cost.
pub const UPSAMPLE_TEXELS_PER_LOBE: f64 = 8.0;

/// The smallest face a kernel runs at before its mip is interpolated.
pub const MIN_UPSAMPLE_FROM: u32 = 16;

/// The roughest GGX alpha whose mips are interpolated: the prefiltered radiance has a
/// kink where a bright source crosses R's horizon (the max(n.l, 0) cut), of height
/// D(45 deg) / D(0) ~ alpha^4 / 0.25 of the lobe's peak; at alpha <= 1/8 it is below
/// 1e-3, so the function is smooth where it matters. Rougher mips are small anyway.
/// (At alpha 0.56, face 32 from 16, a 50 000-nit sun's p99 was 3.5 %.)
pub const MAX_UPSAMPLE_ALPHA: f64 = 0.125;

/// The lobe radius of a GGX mip, 2 alpha (radians, in l; the half-vector's 1/25-of-peak
/// angle is ~ 2.2 alpha / 2 for small alpha), at least 2e-4.
#[must_use]
pub fn lobe_radius(alpha: f64) -> f64 {
    2.0 * alpha.max(1e-4)
}

/// The angle a cube texel of a face of `n` texels spans, ~ (pi/2) / n radians (its
/// largest, at the face centre).
#[must_use]
pub fn texel_angle(n: u32) -> f64 {
    std::f64::consts::FRAC_PI_2 / f64::from(n)
}

/// The face a mip of face `size`, GGX `alpha`, is summed at, if smaller.
#[must_use]
pub fn upsample_from(size: u32, alpha: f64) -> Option<u32> {
    if alpha > MAX_UPSAMPLE_ALPHA {
        return None;
    }
    let lobe = lobe_radius(alpha);
    let mut n = size;
    while n / 2 >= MIN_UPSAMPLE_FROM && lobe >= UPSAMPLE_TEXELS_PER_LOBE * texel_angle(n / 2) {
        n /= 2;
    }
    (n < size).then_some(n)
}

/// The smallest source face any level sums.
pub const MIN_SOURCE: u32 = 16;

impl FastLevel {
    /// The runs of every output tile of a level of face size `size`, over a pyramid of
    /// face sizes `sizes` (largest first, halving; the coarsest is 8).
    ///
    /// A quadtree cut, decided per tile by texel centres (so the chosen texels tile the
    /// sphere exactly for every texel of the tile): from the coarsest level down, a
    /// texel is replaced by its four children (consecutive in the Morton layout) while
    /// it is coarser than the far level, or at the far level within the cone widened by
    /// the tile's own angular radius (its children are then taken down to the near
    /// level), or, coarser than the far level by 2^k, within 2^k cones of the tile (the
    /// far rings: the tail's quadrature error is ~ texel size / distance, so doubling
    /// both keeps it; without them the far field would cost output^2 x far^2). A texel
    /// whose centre is more than pi/2 plus the tile radius from the tile's centre is
    /// dropped: the kernel's max(R.l, 0) is 0 there for every texel of the tile.
    #[must_use]
    pub fn tile_runs(&self, size: u32, sizes: &[u32]) -> TileRuns {
        let kn = size_index(sizes, self.near_size);
        let kf = size_index(sizes, self.far_size).max(kn);
        let kc = sizes.len() - 1;
        let all_near = self.cone_cos <= -1.0;
        quadtree_runs(size, sizes, kn, |radius| {
            // cos of the radius within which a texel of level k is refined.
            let refine_cos: Vec<f64> = (0..=kc)
                .map(|l| {
                    if l <= kn {
                        return 2.0;
                    }
                    if all_near || l < kf {
                        return -2.0;
                    }
                    let reach = self.cone * f64::from(1u32 << (l - kf)) + radius;
                    if reach >= std::f64::consts::PI {
                        -2.0
                    } else {
                        reach.cos()
                    }
                })
                .collect();
            let drop_cos = -radius.sin();
            move |l: usize, cos_d: f64| {
                if cos_d > refine_cos[l] {
                    Cut::Refine
                } else if cos_d <= drop_cos {
                    Cut::Drop
                } else {
                    Cut::Keep
                }
            }
        })
    }
}

/// What a backend's kernel sums for one cube of the fast path, decided once here for
/// both backends: the face size, the kernel's constants (GGX: a2 = alpha^2,
/// c = (1 - a2) / 2; the irradiance's clamped cosine: a2 = 1, c = 0) and per output tile
/// its runs of the source pyramid and of the sparse tree.
#[derive(Clone, Debug)]
pub struct KernelCut {
    /// Output face size.
    pub size: u32,
    /// The kernel's a2.
    pub a2: f32,
    /// The kernel's c.
    pub c: f32,
    /// 1 / the kernel's integral over the sphere ([`crate::math::brdf::ggx_kernel_integral`]):
    /// the sparse set's sum is normalised by it, not by the pyramid's sum of weights. The
    /// pyramid's own weights normalise its own radiance, so their quadrature error cancels
    /// between its numerator and denominator; the sparse texels are summed exactly, and
    /// divided by the pyramid's weights they would take on that error in full (a sun
    /// holding most of the energy was off by the pyramid's quadrature error, ~0.5 % at
    /// mip 1).
    pub sparse_norm: f32,
    /// Per tile, its runs of the pyramid (`FastLevel::tile_runs`).
    pub pyramid: TileRuns,
    /// Per tile, its runs of the sparse tree (`SparseTree::tile_runs`).
    pub sparse: TileRuns,
}

impl KernelCut {
    /// A specular mip >= 1 at its face size `level.size`, over `pyramid` (its face sizes
    /// and its floor, [`SourcePyramid::floor_luminance`]).
    #[must_use]
    pub fn specular(
        level: &SpecularLevel,
        fast: &FastLevel,
        pyramid: &SourcePyramid,
        tree: &SparseTree,
    ) -> Self {
        let (sizes, floor) = (pyramid.sizes(), pyramid.floor_luminance());
        let a2 = (level.alpha * level.alpha) as f32;
        KernelCut {
            size: level.size,
            a2,
            c: 0.5 * (1.0 - a2),
            sparse_norm: (1.0 / crate::math::brdf::ggx_kernel_integral(f64::from(a2))) as f32,
            pyramid: fast.tile_runs(level.size, sizes),
            sparse: tree.tile_runs(level.size, Lobe::Ggx(level.alpha), fast.aggregate, floor),
        }
    }

    /// The irradiance cube of face `size` ([`FastPlan::irradiance_level`]).
    #[must_use]
    pub fn irradiance(
        size: u32,
        plan: &FastPlan,
        pyramid: &SourcePyramid,
        tree: &SparseTree,
    ) -> Self {
        let (sizes, floor) = (pyramid.sizes(), pyramid.floor_luminance());
        KernelCut {
            size,
            a2: 1.0,
            c: 0.0,
            sparse_norm: (1.0 / std::f64::consts::PI) as f32,
            pyramid: plan.irradiance_level().tile_runs(size, sizes),
            sparse: tree.tile_runs(size, Lobe::Ggx(1.0), plan.aggregate, floor),
        }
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
    /// Which texels go to the sparse exact set.
    pub bright: crate::plan::source::BrightRule,
    /// The sparse clusters' tolerance ([`FastKnobs::aggregate`]).
    pub aggregate: f64,
    /// The pyramid's terms' tolerance (`plan::certify`; 0: none).
    pub tolerance: f64,
    /// Charlie mip 0's check of its upsampled rest (`plan::charlie::failed_tiles`):
    /// what level 0 leaves of the tolerance, (1 - [`LEVEL0_SHARE`]) of it. The ring is
    /// walked exactly over level 0's rest and the sparse set's arcs are exact, so level
    /// 0's own error and the upsample are the mip's two errors. 0: every texel walked.
    pub ring_tolerance: f64,
    /// Level 0's area resample.
    pub area: AreaRule,
}

impl FastPlan {
    /// The irradiance as a level: everything at `irradiance_source` (no cone, no rings),
    /// the far hemisphere dropped.
    #[must_use]
    pub fn irradiance_level(&self) -> FastLevel {
        FastLevel {
            near_size: self.irradiance_source,
            far_size: self.irradiance_source,
            cone_cos: -1.0,
            cone: std::f64::consts::PI,
            upsample_from: None,
            aggregate: self.aggregate,
            tolerance: self.tolerance,
        }
    }

    /// Chooses the sources of every level, from each mip's [`lobe_radius`].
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
            aggregate,
            interpolate,
            tolerance,
        } = knobs;
        let tolerance = tolerance.max(0.0);
        let far_ratio = far_ratio.max(1).next_power_of_two();
        let top = spec.levels[0].size.max(8);
        let levels: Vec<FastLevel> = spec
            .levels
            .iter()
            .map(|l| {
                let lobe = lobe_radius(l.alpha);
                // per_lobe texels of texel_angle(want) per lobe radius.
                let want = (std::f64::consts::FRAC_PI_2 * per_lobe / lobe).ceil() as u32;
                // At least 16: the roughest mips' error is set by the source's texel size
                // (0.3 % at 8, and 16 costs nothing at those output sizes). The floor is
                // a function of roughness alone, its value at a 256 face's mips (size
                // 256 / 2^(4 r)), so the near set does not grow with the output size:
                // the quadrature error is set by source texels per lobe, not by how
                // densely the output samples it.
                let floor =
                    (min_near_ratio * 256.0 * (-4.0 * l.perceptual_roughness).exp2()).ceil() as u32;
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
                    upsample_from: upsample_from(l.size, l.alpha).filter(|_| interpolate),
                    aggregate: aggregate.max(0.0),
                    tolerance: PYRAMID_SHARE * tolerance,
                }
            })
            .collect();
        let source_size = levels
            .iter()
            .skip(1)
            .map(|l| l.near_size)
            .max()
            .unwrap_or(8);
        // The certificate refines terms down to the pyramid's top: up to 4x the finest
        // first-cut level (the top level's terms then meet the bound on every probe the
        // family and the shipped ones hold), never past level 0.
        let source_size = if tolerance > 0.0 {
            (4 * source_size).min(top)
        } else {
            source_size
        };
        FastPlan {
            levels,
            irradiance_source: 32.min(top),
            source_size: source_size.max(32.min(top)),
            bright: crate::plan::source::BrightRule {
                ratio: if sun_ratio > 0.0 {
                    sun_ratio
                } else {
                    f64::INFINITY
                },
                max_texels: 1 << 16,
                split: crate::plan::source::SplitRule::new(
                    spec.levels
                        .iter()
                        .skip(1)
                        .map(|l| l.alpha)
                        .fold(1.0, f64::min),
                    QUADRATURE_SHARE * tolerance,
                ),
            },
            aggregate: aggregate.max(0.0),
            tolerance: PYRAMID_SHARE * tolerance,
            ring_tolerance: (1.0 - LEVEL0_SHARE) * tolerance,
            area: AreaRule {
                segments,
                density: density.max(1),
                tolerance: if tolerance > 0.0 {
                    LEVEL0_SHARE * tolerance
                } else {
                    LEVEL0_TOLERANCE
                },
            },
        }
    }
}

#[cfg(test)]
mod tests;

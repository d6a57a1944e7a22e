//! The Charlie (sheen) cube's plan: per mip the sheen roughness, the pyramid level the
//! kernel sums and its tile runs, the sparse set's part (the tree's cut for the mip's
//! kernel, or on mip 0 the ring cells each tile reaches) and the ring's walk. Decided
//! once, here, for both backends (contract, "Charlie cube").
//!
//! The definition is the Khronos glTF Sample Renderer's prefilter
//! (KhronosGroup/glTF-Sample-Renderer, `source/shaders/ibl_filtering.frag`,
//! `filterColor` with `u_distribution == cCharlie`, mip m at `roughness = m /
//! (mipmapLevels - 1)` in `source/ibl_sampler.js` `cubeMapToSheen`): half vectors h are
//! drawn with density D(h) (n.h) (`Charlie()`: sin(theta_h) = xi^(alpha / (2 alpha +
//! 1)), alpha = r^2), l = reflect(-n, h), and the texel is sum L(l) (n.l) / sum (n.l)
//! over the samples with n.l > 0. Its limit is
//!
//!   C(R, r) = Integral L(l) D(h) max(R.l, 0) dl / Integral D(h) max(R.l, 0) dl,
//!
//! and with mu = R.l, sin^2(theta_h) = (1 - mu) / 2, the kernel is
//! D(h) max(mu, 0) ~ mu (1 - mu)^(1 / (2 alpha)) up to a constant; normalised over the
//! sphere it is `kernel(mu) = (k + 2)(k + 4) / (8 pi) mu (1 - mu)^(k/2)`, k = 1/alpha
//! (Integral_0^1 mu (1 - mu)^(k/2) dmu = 4 / ((k + 2)(k + 4))).
//!
//! Each mip >= 1 is the kernel-weighted mean over one level of the source pyramid (the
//! probe box-filtered onto a cube, the sparse bright set taken out), exact quadrature
//! of that box-filtered probe: sum K(R.l) L dw / sum K(R.l) dw over every texel of the
//! level, with K(mu) = max(mu, 0) (1 - mu)^(k/2). The level is chosen here so that its
//! texels are a quarter of the kernel's width (its peak lies 2 alpha / (1 + 2 alpha)
//! radians above R's horizon) or finer. The Sample Renderer's importance sampling with
//! filtered lookups was tried first: with 610 samples its error against the exact
//! integral was 2-3 % on a real probe (sharp window edges), both at the matched lookup
//! level and 2 levels finer, so the sum is taken over every texel instead. The sparse set
//! is added to the numerator with its exact texel solid angles (as in the GGX fast path).
//!
//! Mip 0 (r = 0): the Sample Renderer's sampler degenerates there (every half vector on
//! the horizon, l = -n, all rejected, so its mip 0 is black). This bake stores the
//! limit r -> 0+ instead, continuous with the other mips: as alpha -> 0 the kernel
//! concentrates on mu -> 0+, so C(R, 0) is the mean of L over the great circle
//! perpendicular to R (uniform in azimuth), taken on the specular cube's level 0 (the
//! whole probe box-filtered at the chain's top face, as every level-0 texel is). It is
//! split like the lobes: the rest (level 0 without the sparse bright set, its contrast
//! bounded by the sparse threshold) walked exactly along the circle ([`ring_rest`]); the
//! sparse set's part of each texel it reaches ([`RingCell`], listed per output tile by
//! [`ring_cell_runs`]) times the exact angle of the circle inside that texel (one arc,
//! where four half circles overlap, from the half-spaces' bounds on the tangent of the
//! angle along the circle: one `atan2`), so a sun's contribution does not
//! depend on how the walk meets its few texels.
//!
//! The walk: a great circle is a straight line on every cube face it crosses (the face is a
//! gnomonic projection), so on each face the circle perpendicular to R is the line R.o + a
//! R.u + b R.v = 0 of the face coordinates (a, b), taken along the axis it is at most 45
//! deg to; its integral over the face's piecewise-constant texels is exact (each column's
//! piece split between the at most two texels it crosses). It is walked row by row, not
//! column by column: between two row crossings the line lies in one row, where its integral
//! is the difference of the row's prefix sums (its antiderivative) at the ends, so a face
//! costs one step per row crossed (at most one per column; studio, face 256, mip 0: 1.05
//! -> 0.74 s). Summed along the line, the two reads of each crossing telescope into one
//! difference of adjacent rows' prefix sums, which [`ring_rest`] stores: one read per
//! crossing, not two. Along the line at distance P from the face centre, the circle's
//! angle is d(theta) = sqrt(1 + P^2) ds / (1 + a^2 + b^2), and with ds = sqrt(1 + m^2) da
//! (m the slope) and R, o, u, v unit and orthonormal, sqrt(1 + P^2)
//! sqrt(1 + m^2) = 1 / |R.v| (or |R.u|, the larger): so each face's pieces are weighted by
//! their length in columns / |R.v| times w = 1 / (1 + a^2 + b^2) at the texel centre
//! ([`ring_rest`] premultiplies it), and the mean is divided by the same sum of weights (a
//! constant gives itself exactly). Against the exact ring (every crossing sorted, exact
//! angles; `bench::charlie::exact_ring`) the only difference is w taken at the texel
//! centre, whose first-order part cancels along the line. It replaced points uniform in
//! angle, nearest texel, 2 per texel, which erred at every texel boundary the circle
//! crosses (`iblbake bench --charlie`, studio, face 128, where mip 0 is walked at every
//! texel: rel-RMSE 0.20 % -> 0.003 %; face 256, default: 0.27 % -> 0.15 %, p99 1.09 % ->
//! 0.52 %, 4.3 -> 1.6 s).

use crate::plan::fast::{quadtree_runs, Cut, TileRuns};
use crate::plan::sparse::{Lobe, SparseTree};
use crate::plan::specular::SpecularPlan;
use std::f64::consts::{FRAC_PI_2, PI};

mod check;
mod ring;
pub use check::{check_texels, failed_tiles, CHECKS_PER_TILE};
pub use ring::{face_line, ring_block, ring_cell_runs, ring_cells, ring_rest, RingCell, RingWalk};

/// Source texels per kernel width (its peak's distance above the horizon).
pub const TEXELS_PER_WIDTH: f64 = 4.0;
/// Mips >= 1: output texels per kernel width at which the rest's part is summed before
/// it is upsampled ([`CharlieLevel::passes`]): half the source level's
/// [`TEXELS_PER_WIDTH`]. Measured (`iblbake bench --charlie`, docs/bench): mip 1's
/// rel-RMSE against the brute force 0.01-0.03 % summed at every texel, 0.01-0.05 % at
/// this.
pub const REST_TEXELS_PER_WIDTH: u32 = 2;
/// The smallest face the rest's part of mips >= 1 is summed at (the spline's taps
/// across the seams need it; below, at 8 or 16, p99 rose to 1.5 %).
pub const MIN_REST_SIZE: u32 = 32;
/// Mip 0: the largest face at which the rest's ring is walked before it is upsampled
/// ([`CharlieLevel::passes`]; the walk's cells that disagree with the upsample are
/// walked again at full size, with their neighbours). Measured against the exact ring
/// (`iblbake bench --charlie`, docs/bench/2026-12-25-2cpu-x86_64-charlie-check, three
/// probes, default): mip 0 rel-RMSE 0.04-0.16 %, p99 0.23-0.40 % at faces 256 and 512
/// (0.09-0.26 % and 0.26-1.17 % with one check texel in each cell's middle alone).
pub const RING_REST_SIZE: u32 = 128;

/// One mip of the Charlie cube.
#[derive(Clone, Debug, PartialEq)]
pub struct CharlieLevel {
    /// Face size in texels (the specular chain's).
    pub size: u32,
    /// Sheen (perceptual) roughness r of this mip (the specular chain's mapping).
    pub perceptual_roughness: f64,
    /// alpha = r^2 (0 for mip 0, the ring limit).
    pub alpha: f64,
    /// Index into the source pyramid's levels (`plan::source::SourcePyramid::levels`)
    /// of the level summed (mips >= 1).
    pub source_level: u32,
    /// k / 2 = 1 / (2 alpha): the kernel's exponent of (1 - mu) (0 on the ring).
    pub half_k: f64,
    /// The far side of the kernel towards R, where texels may be coarser
    /// ([`CharlieLevel::tile_runs`]): mu above which K(mu) is below 1/10 of its peak,
    /// then below 1/100 (> 1: none).
    pub cap_mu: [f64; 2],
    /// The fraction of a texel's value its error may reach (the fast plan's
    /// `ring_tolerance`): mip 0's check of its upsampled rest ([`failed_tiles`]).
    pub tolerance: f64,
    /// The sparse clusters' tolerance (the fast plan's `FastKnobs::aggregate`): the
    /// sparse set's part of mips >= 1 sums a cluster as one term where its bound for
    /// this mip's kernel allows ([`CharlieLevel::sun_runs`]).
    pub aggregate: f64,
    /// The face size at which the rest's part is summed ([`CharlieLevel::passes`]):
    /// mips >= 1 at [`REST_TEXELS_PER_WIDTH`] (at least [`MIN_REST_SIZE`]), mip 0 at
    /// most [`RING_REST_SIZE`]; never above `size`.
    pub rest_size: u32,
}

/// What one kernel pass over a Charlie mip's texels sums ([`CharlieLevel::passes`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CharliePart {
    /// The whole texel: the pyramid's sum and the sparse set over its denominator (mips
    /// >= 1), or the ring's points and cells (mip 0).
    Whole,
    /// The rest's part alone: sum K L dw / sum K dw over the level's runs, or the
    /// ring's points.
    Rest,
    /// The sparse set's part alone: over the kernel's exact normalisation
    /// ([`kernel_norm`]) in place of the pyramid's denominator, or the ring's cells.
    Sun,
}

/// Integral of K(R . l) dl over the sphere, K(mu) = max(mu, 0) (1 - mu)^h:
/// 2 pi Integral_0^1 mu (1 - mu)^h dmu = 2 pi / ((h + 1)(h + 2)) (sr). f32: the kernels'.
#[must_use]
pub fn kernel_norm(half_k: f32) -> f32 {
    std::f32::consts::TAU / ((half_k + 1.0) * (half_k + 2.0))
}

impl CharlieLevel {
    /// Whether this is mip 0's ring limit.
    #[must_use]
    pub fn is_ring(&self) -> bool {
        self.alpha == 0.0
    }

    /// The kernel passes that make this mip: one whole pass, or, where the rest is
    /// summed at a coarser face (`rest_size < size`), the rest there (to be upsampled
    /// by `Cubemap::upsample_smooth`) and the sparse set at full size, added.
    ///
    /// Why the split holds: the rest's part is the probe without its bright texels
    /// convolved with K (mips >= 1; the plan's source level puts 4 texels across the
    /// kernel's width), a smooth function of R, so summing it at every output texel only
    /// resamples it (measured 0.01-0.06 % rel-RMSE); the sparse set's part follows K
    /// itself, kink at the horizon included, and stays per texel (the sparse tree's cut,
    /// [`CharlieLevel::sun_runs`]: clusters as one term only where the bound allows). Mip
    /// 0's rest averaged along a great circle is smooth only where the rest has no compact
    /// features (a feature puts a ridge as narrow as itself into the ring), so the backend
    /// then walks one texel per check cell at full size, the one farthest from the coarse
    /// texel centres ([`check_texels`]), and every texel of the cells where it differs
    /// from the upsample by more than the tolerance and of their eight neighbours
    /// ([`failed_tiles`]); the bright texels' exact arcs are added per texel. Measured
    /// against the brute force per mip (`iblbake bench --charlie`, tests/charlie.rs).
    #[must_use]
    pub fn passes(&self) -> Vec<(CharlieLevel, CharliePart)> {
        if self.rest_size >= self.size {
            return vec![(self.clone(), CharliePart::Whole)];
        }
        let coarse = CharlieLevel {
            size: self.rest_size,
            ..self.clone()
        };
        vec![
            (coarse, CharliePart::Rest),
            (self.clone(), CharliePart::Sun),
        ]
    }
}

/// The normalised Charlie kernel in l-space at mu = R.l: integrates to 1 over the
/// sphere (1/sr), zero for mu <= 0. `alpha > 0`.
#[must_use]
pub fn kernel(mu: f64, alpha: f64) -> f64 {
    if mu <= 0.0 {
        return 0.0;
    }
    let k = 1.0 / alpha;
    (k + 2.0) * (k + 4.0) / (8.0 * PI) * mu * (1.0 - mu).max(0.0).powf(0.5 * k)
}

/// The Charlie cube's plan.
#[derive(Clone, Debug, PartialEq)]
pub struct CharliePlan {
    /// Every mip, level 0 first.
    pub levels: Vec<CharlieLevel>,
}

impl CharliePlan {
    /// The plan of the chain `spec` (same sizes and roughness mapping) over a source
    /// pyramid of `pyramid_levels` levels whose top face is `pyramid_top` (then halving),
    /// held to `tolerance` ([`CharlieLevel::tolerance`]), its sparse clusters to
    /// `aggregate` ([`CharlieLevel::aggregate`]).
    #[must_use]
    pub fn new(
        spec: &SpecularPlan,
        pyramid_top: u32,
        pyramid_levels: usize,
        tolerance: f64,
        aggregate: f64,
    ) -> Self {
        let levels = spec
            .levels
            .iter()
            .map(|l| {
                let r = l.perceptual_roughness;
                if r <= 0.0 {
                    return CharlieLevel {
                        size: l.size,
                        perceptual_roughness: 0.0,
                        alpha: 0.0,
                        source_level: 0,
                        half_k: 0.0,
                        cap_mu: [2.0; 2],
                        tolerance,
                        aggregate,
                        rest_size: l.size.min(RING_REST_SIZE),
                    };
                }
                let alpha = r * r;
                // The kernel's peak above the horizon (in mu ~ radians there).
                let width = 2.0 * alpha / (1.0 + 2.0 * alpha);
                let want = (TEXELS_PER_WIDTH * FRAC_PI_2 / width).ceil() as u32;
                let size = want.next_power_of_two().clamp(8, pyramid_top.max(8));
                let index = (pyramid_top.max(8) / size).trailing_zeros();
                CharlieLevel {
                    size: l.size,
                    perceptual_roughness: r,
                    alpha,
                    source_level: index.min(pyramid_levels.saturating_sub(1) as u32),
                    half_k: 0.5 / alpha,
                    cap_mu: [0.1, 0.01].map(|f| falls_to(0.5 / alpha, f)),
                    tolerance,
                    aggregate,
                    rest_size: (size / (TEXELS_PER_WIDTH as u32 / REST_TEXELS_PER_WIDTH))
                        .max(MIN_REST_SIZE)
                        .min(l.size),
                }
            })
            .collect();
        CharliePlan { levels }
    }
}

/// The mu > 1/(1 + h) (the peak of mu (1 - mu)^h) at which the kernel has fallen to
/// `fraction` of its peak, by bisection (it decreases from the peak to 0 at mu = 1).
fn falls_to(h: f64, fraction: f64) -> f64 {
    let k = |mu: f64| mu * (1.0 - mu).powf(h);
    let peak = 1.0 / (1.0 + h);
    let target = fraction * k(peak);
    let (mut lo, mut hi) = (peak, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if k(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl CharlieLevel {
    /// The runs of pyramid texels every output tile of this mip sums (mips >= 1), over
    /// a pyramid of face sizes `sizes`: a quadtree cut (`plan::fast::quadtree_runs`)
    /// that keeps the plan's level wherever the kernel is large or could be for some
    /// texel of the tile, takes the level 2x coarser where for every texel of the tile
    /// the kernel is below 1/10 of its peak (mu > `cap_mu[0]`, towards R) and 4x
    /// coarser below 1/100, and drops what is below every tile texel's horizon
    /// (K = 0 for mu <= 0). A texel's extent is bounded by 1.5 / n radians (its centre
    /// to a corner: ~sqrt(2) / n at a face's centre, less elsewhere).
    ///
    /// Why the caps are safe: the plan's level puts 4 texels across the kernel's width;
    /// where K < peak / 10, K's log-slope is ~h / (1 - mu), so a 2x coarser texel
    /// changes K by a factor ~1.7 across it, a midpoint-rule error of ~1 % of a part
    /// that holds a few % of the weight (measured in tests/charlie.rs against the
    /// brute force over every texel).
    #[must_use]
    pub fn tile_runs(&self, sizes: &[u32]) -> TileRuns {
        let kb = self.source_level as usize;
        let kc = sizes.len() - 1;
        let theta_cap = self.cap_mu.map(|m| if m < 1.0 { m.acos() } else { -1.0 });
        quadtree_runs(self.size, sizes, kb, |radius| {
            move |l: usize, cos_d: f64| {
                let rho = 1.5 / f64::from(sizes[l]);
                let theta = cos_d.clamp(-1.0, 1.0).acos();
                if theta - rho >= FRAC_PI_2 + radius || (l == kb && theta >= FRAC_PI_2 + radius) {
                    return Cut::Drop;
                }
                // Inside the cap of tier c for every texel of the tile and of this texel.
                let inside = |c: usize| theta + rho + radius <= theta_cap[c];
                let keep = l == kb
                    || (l == kb + 1 && l <= kc && inside(0))
                    || (l == kb + 2 && l <= kc && inside(1));
                if keep {
                    Cut::Keep
                } else {
                    Cut::Refine
                }
            }
        })
    }

    /// Per output tile of a mip >= 1, the runs of the sparse tree's set (texels and
    /// cluster aggregates) its sparse part sums ([`CharliePart::Sun`]): the tree's cut
    /// for this mip's kernel (`Lobe::Charlie`) at [`CharlieLevel::aggregate`], held near
    /// the horizon to `floor` (`SourcePyramid::floor_luminance`); a cluster below every
    /// texel's horizon is dropped. The kernel's ring-shaped peak and its kink at the
    /// horizon keep the texels themselves there; a cluster well inside the cap, or small
    /// against the lobe's width, is one term.
    #[must_use]
    pub fn sun_runs(&self, tree: &SparseTree, floor: f64) -> TileRuns {
        tree.tile_runs(self.size, Lobe::Charlie(self.half_k), self.aggregate, floor)
    }
}

/// The unnormalised kernel K(mu) = max(mu, 0) (1 - mu)^(1 / (2 alpha)) of both sums.
#[must_use]
pub fn kernel_unnormalised(mu: f32, half_k: f32) -> f32 {
    if mu <= 0.0 {
        0.0
    } else {
        mu * (1.0 - mu).max(0.0).powf(half_k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::brdf::d_charlie;
    use crate::math::direction::{cube_texel_direction, CubeFace};
    use crate::math::quadrature::GaussLegendre;
    use crate::plan::specular::RoughnessMapping;

    #[test]
    fn kernel_is_the_normalised_charlie_lobe() {
        // Against D(h) max(R.l, 0) integrated directly over l (theta_l, graded near pi/2).
        let gl = GaussLegendre::new(24);
        for r in [0.1, 0.25, 0.5, 1.0] {
            let alpha = r * r;
            let mut z = 0.0;
            let mut kz = 0.0;
            let mut a = 0.0;
            let mut w = 0.5;
            while a < std::f64::consts::FRAC_PI_2 - 1e-9 {
                let b = (a + w).min(std::f64::consts::FRAC_PI_2);
                z += gl.integrate(a, b, |t: f64| {
                    2.0 * PI * d_charlie((0.5 * t).cos(), alpha) * t.cos() * t.sin()
                });
                kz += gl.integrate(a, b, |t: f64| 2.0 * PI * kernel(t.cos(), alpha) * t.sin());
                a = b;
                w = (w * 0.5).max(1e-4);
            }
            assert!((kz - 1.0).abs() < 1e-9, "r={r}: {kz}");
            // The shapes agree: kernel = D max(mu, 0) / Z at some mu.
            let mu: f64 = 0.3;
            let d = d_charlie(((1.0 + mu) / 2.0).sqrt(), alpha) * mu / z;
            assert!((kernel(mu, alpha) / d - 1.0).abs() < 1e-8, "r={r}");
        }
    }

    #[test]
    fn tile_runs_cover_every_texel_above_the_horizon_once() {
        use crate::plan::fast::{level_offsets, source_index, tiles_per_side};
        let spec = SpecularPlan::new(256, 16, RoughnessMapping::Linear).unwrap();
        let sizes = [64u32, 32, 16, 8];
        let p = CharliePlan::new(&spec, 64, sizes.len(), 5e-3, 1e-3);
        let offsets = level_offsets(&sizes);
        let mut evaluations = [0u64; 2];
        for level in &p.levels[1..] {
            let runs = level.tile_runs(&sizes);
            let kb = level.source_level as usize;
            let nb = sizes[kb];
            let t = crate::plan::fast::TILE.min(level.size);
            assert_eq!(
                runs.tiles.len() as u32,
                6 * tiles_per_side(level.size).pow(2)
            );
            for (tile, &[a, b]) in runs.tiles.iter().enumerate() {
                // Every finest-level texel: how often the kept texels cover it.
                let mut covered = vec![0u8; 6 * (nb * nb) as usize];
                let mut kept = 0u64;
                for &[lo, hi] in &runs.runs[a as usize..b as usize] {
                    for g in lo..hi {
                        let l = offsets.iter().rposition(|&o| o <= g).unwrap();
                        let i = g - offsets[l];
                        // A texel of level l covers 4^(l - kb) consecutive finest texels.
                        let span = 4u32.pow((l - kb) as u32);
                        let face_len = sizes[l] * sizes[l];
                        let (face, local) = (i / face_len, i % face_len);
                        let start = face * nb * nb + local * span;
                        for c in start..start + span {
                            covered[c as usize] += 1;
                        }
                        kept += 1;
                    }
                }
                evaluations[0] += kept * u64::from(t * t);
                evaluations[1] += 6 * u64::from(nb * nb) * u64::from(t * t);
                // The tile's centre texel: every finest texel above its horizon is kept.
                let per_side = tiles_per_side(level.size);
                let face = CubeFace::ALL[tile / (per_side * per_side) as usize];
                let (ti, tj) = (tile as u32 % per_side, (tile as u32 / per_side) % per_side);
                let r = cube_texel_direction(face, ti * t + t / 2, tj * t + t / 2, level.size);
                for f in CubeFace::ALL {
                    for j in 0..nb {
                        for i in 0..nb {
                            let k = source_index(f.index(), i, j, nb);
                            let c = covered[k];
                            assert!(c <= 1, "tile {tile}: a texel covered {c} times");
                            if r.dot(cube_texel_direction(f, i, j, nb)) > 0.0 {
                                assert_eq!(c, 1, "tile {tile}: a texel above the horizon left out");
                            }
                        }
                    }
                }
            }
        }
        // The cut's saving over summing the whole level (printed for the note).
        eprintln!(
            "charlie mips >= 1 at face 256: {} kernel evaluations against {} ({:.2}x)",
            evaluations[0],
            evaluations[1],
            evaluations[1] as f64 / evaluations[0] as f64
        );
        assert!(evaluations[0] * 2 < evaluations[1]);
    }

    #[test]
    fn plan_follows_the_chain_and_its_levels_resolve_the_kernel() {
        let spec = SpecularPlan::new(256, 16, RoughnessMapping::Linear).unwrap();
        let p = CharliePlan::new(&spec, 64, 4, 5e-3, 1e-3);
        assert_eq!(p.levels.len(), 5);
        assert!(p.levels[0].is_ring() && p.levels[0].rest_size == RING_REST_SIZE);
        let sizes: Vec<u32> = p.levels[1..].iter().map(|l| 64 >> l.source_level).collect();
        assert_eq!(sizes, [64, 32, 16, 16]);
    }
}

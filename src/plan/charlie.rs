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
//! is the difference of the row's antiderivative at the ends ([`ring_rest`] holds each
//! row's prefix sums), so a face costs one step per row crossed (at most one per column;
//! studio, face 256, mip 0: 1.05 -> 0.74 s). The two ends of each crossing telescope into
//! one difference of adjacent rows' prefix sums, which [`ring_rest`] stores: one read per
//! crossing, not two. Along the line at distance P from the face
//! centre, the circle's angle is d(theta) = sqrt(1 + P^2) ds / (1 + a^2 + b^2), and with ds
//! = sqrt(1 + m^2) da (m the slope) and R, o, u, v unit and orthonormal, sqrt(1 + P^2)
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

use crate::math::direction::{cube_texel_direction, CubeFace};
use crate::plan::fast::{quadtree_runs, Cut, TileRuns};
use crate::plan::sparse::{Lobe, SparseTree};
use crate::plan::specular::SpecularPlan;
use crate::texture::Cubemap;
use std::f64::consts::{FRAC_PI_2, PI};

mod check;
pub use check::{check_texels, failed_tiles, CHECKS_PER_TILE};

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
/// walked again at full size). Measured against the exact ring (`iblbake bench
/// --charlie`, docs/bench/2026-12-25-2cpu-x86_64-charlie-walk, three probes, default): mip 0
/// rel-RMSE 0.09-0.26 %, p99 0.26-1.17 % at faces 256 and 512.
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
    /// tolerance): mip 0's check of its upsampled rest ([`failed_tiles`]).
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
    /// then walks one texel per output tile at full size ([`check_texels`]) and every texel
    /// of the tiles where it differs from the upsample by more than the tolerance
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

/// One texel of the chain's level 0 that holds part of the sparse bright set, as mip 0's
/// ring sees it: the texel is the intersection of four half-spaces through the origin
/// (its edges are great-circle arcs), so the circle meets it in one arc, the overlap of
/// four half circles. f32: the kernels' inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingCell {
    /// The texel centre's direction.
    pub centre: [f32; 3],
    /// sin of the texel's angular radius (its farthest corner from the centre, widened
    /// by 0.1 %): a circle perpendicular to R with |R . centre| above it misses the texel.
    pub reach_sin: f32,
    /// The four half-spaces' normals p (p . d >= 0 inside): a >= a0, a <= a1, b >= b0,
    /// b <= b1 in the face coordinates of `math::direction::CubeFace::direction`.
    pub planes: [[f32; 3]; 4],
    /// The sparse set's part of the texel's radiance (RGB): level 0 minus the rest.
    pub radiance: [f32; 3],
}

/// The ring cells of level 0 `top` (the whole probe) against `rest` (the same texels
/// without the sparse set): every texel where they differ, face-major, row-major.
#[must_use]
pub fn ring_cells(top: &Cubemap, rest: &Cubemap) -> Vec<RingCell> {
    let n = top.size;
    let mut cells = Vec::new();
    for face in CubeFace::ALL {
        let o = face.direction(0.0, 0.0);
        let (u, v) = (face.direction(1.0, 0.0) - o, face.direction(0.0, 1.0) - o);
        for j in 0..n {
            for i in 0..n {
                let (t, r) = (top.get(face, i, j), rest.get(face, i, j));
                if t == r {
                    continue;
                }
                let edge = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
                let (a0, a1, b0, b1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                let c = cube_texel_direction(face, i, j, n);
                let reach = [(a0, b0), (a1, b0), (a0, b1), (a1, b1)]
                    .iter()
                    .map(|&(a, b)| {
                        c.dot(face.direction(a, b).normalize())
                            .clamp(-1.0, 1.0)
                            .acos()
                    })
                    .fold(0.0, f64::max)
                    * 1.001;
                let planes = [u - a0 * o, a1 * o - u, v - b0 * o, b1 * o - v]
                    .map(|p| p.normalize().as_vec3().to_array());
                cells.push(RingCell {
                    centre: c.as_vec3().to_array(),
                    reach_sin: reach.sin() as f32,
                    planes,
                    radiance: [0, 1, 2].map(|ch| (t[ch] - r[ch]).max(0.0)),
                });
            }
        }
    }
    cells
}

/// The rest as mip 0's walk reads it (module doc): per texel of `rest`, its radiance
/// times w and w, w = 1 / (1 + a^2 + b^2) at the texel centre (the circle's angle per
/// unit of line length, up to each face's constant). Row j's prefix sums P_j(0) = 0,
/// P_j(i + 1) = P_j(i) + T_j(i), linearly interpolated, are the exact antiderivative of the
/// row's piecewise-constant texels, so the line's integral over x0..x1 of row j is
/// P_j(x1) - P_j(x0). Summed over the rows a line crosses, the two ends of each crossing
/// telescope into one term, Q_k = P_k - P_(k-1) at the crossing of rows k - 1 and k (one
/// read where the rows' two reads were): the walk reads Q at each crossing and P only at
/// its two ends, which lie on a face's edge (x = 0, where P = 0; x = n, the row's total;
/// or in row 0 or n - 1, where the line enters or leaves through the bottom or top).
///
/// Per face n + 2 rows of n + 1 ([`ring_block`]; f64 sums, stored f32): rows 0..n are Q_j
/// (Q_0 = P_0), row n is P_(n-1), row n + 1 the rows' totals P_j(n) (n, then a zero). The
/// six faces face-major, then the six again transposed (rows along b), so that a walk
/// along either axis reads rows.
#[must_use]
pub fn ring_rest(rest: &Cubemap) -> Vec<[f32; 4]> {
    let n = rest.size as usize;
    let coord = |k: usize| 2.0 * (k as f64 + 0.5) / n as f64 - 1.0;
    let texel = |f: usize, i: usize, j: usize| -> [f64; 4] {
        let t = rest.texels[(f * n + j) * n + i].map(f64::from);
        let (a, b) = (coord(i), coord(j));
        let w = 1.0 / (1.0 + a * a + b * b);
        [t[0] * w, t[1] * w, t[2] * w, w]
    };
    let f32s = |v: [f64; 4]| v.map(|x| x as f32);
    let mut out = Vec::with_capacity(12 * ring_block(n));
    // Row k of face f: along a (texel (x, k)), then in the copy along b (texel (k, x)).
    for (f, along_b) in (0..6).map(|f| (f, false)).chain((0..6).map(|f| (f, true))) {
        let mut below = vec![[0.0f64; 4]; n + 1];
        let mut totals = Vec::with_capacity(n + 1);
        for k in 0..n {
            let mut row = vec![[0.0f64; 4]; n + 1];
            for x in 0..n {
                let t = if along_b {
                    texel(f, k, x)
                } else {
                    texel(f, x, k)
                };
                row[x + 1] = std::array::from_fn(|c| row[x][c] + t[c]);
            }
            out.extend(
                row.iter()
                    .zip(&below)
                    .map(|(p, b)| f32s(std::array::from_fn(|c| p[c] - b[c]))),
            );
            totals.push(f32s(row[n]));
            below = row;
        }
        out.extend(below.iter().map(|p| f32s(*p)));
        totals.push([0.0; 4]);
        out.extend(totals);
    }
    out
}

/// Mip 0's rest as its walk reads it, built once per mip and read by every pass of it and
/// by both backends.
#[derive(Clone, Debug)]
pub struct RingWalk {
    /// The rest's face size n.
    pub size: u32,
    /// [`ring_rest`] of the rest: 12 x [`ring_block`] entries.
    pub table: Vec<[f32; 4]>,
}

impl RingWalk {
    /// The walk's table of `rest` (the probe without the sparse set at the chain's top
    /// face).
    #[must_use]
    pub fn new(rest: &Cubemap) -> Self {
        RingWalk {
            size: rest.size,
            table: ring_rest(rest),
        }
    }
}

/// Entries per face of [`ring_rest`] for a rest of face `n`: n + 2 rows of n + 1 (the n
/// rows' differences, the last row's prefix sums, the rows' totals).
#[must_use]
pub fn ring_block(n: usize) -> usize {
    (n + 2) * (n + 1)
}

/// The circle perpendicular to `r` on face `face` (`CubeFace::ALL` order) as the line
/// `ro + a ru + b rv = 0` of the face coordinates of `CubeFace::direction`:
/// `[ro, ru, rv] = [r.o, r.u, r.v]` for the face's centre o and axes u (a), v (b).
#[must_use]
pub fn face_line(face: usize, r: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = r;
    match face {
        0 => [x, -z, -y],
        1 => [-x, z, -y],
        2 => [y, x, z],
        3 => [-y, x, -z],
        4 => [z, x, -y],
        _ => [-z, -x, -y],
    }
}

/// Per output tile of a cube of face `size` (tile order of `plan::tiles::tile_cone`),
/// runs of indices into `cells` of the ring cells some texel of the tile reaches: a
/// circle perpendicular to R meets a cell only if |R . centre| <= the cell's
/// `reach_sin`, and R is within the tile's radius of its centre, so a tile keeps the
/// cells with |centre_tile . centre| <= sin(asin(reach_sin) + radius) (f64, widened by
/// 1e-6). Tested first per block of 4 x 4 tiles, then per tile from the block's list.
#[must_use]
pub fn ring_cell_runs(cells: &[RingCell], size: u32) -> TileRuns {
    use crate::plan::tiles::{collect_runs, push_run, tile_cone, tiles_per_side};
    use rayon::prelude::*;
    let per_side = tiles_per_side(size);
    let reach: Vec<(glam::DVec3, f64)> = cells
        .iter()
        .map(|c| {
            let centre = glam::Vec3::from_array(c.centre).as_dvec3();
            (centre, f64::from(c.reach_sin).clamp(0.0, 1.0).asin())
        })
        .collect();
    let keeps = |centre: glam::DVec3, radius: f64, k: usize| {
        let (c, a) = reach[k];
        centre.dot(c).abs() <= ((a + radius).min(FRAC_PI_2)).sin() + 1e-6
    };
    // Blocks of 4 x 4 tiles: the block's cone is the tile cone of a cube 4x coarser.
    let block = 4u32.min(per_side);
    let blocks = per_side / block;
    let block_size = (size / block).max(1);
    let block_lists: Vec<Vec<u32>> = (0..6 * blocks * blocks)
        .into_par_iter()
        .map(|b| {
            let (_, centre, radius) = tile_cone(b, block_size);
            (0..cells.len() as u32)
                .filter(|&k| keeps(centre, radius, k as usize))
                .collect()
        })
        .collect();
    let per_tile: Vec<Vec<[u32; 2]>> = (0..6 * per_side * per_side)
        .into_par_iter()
        .map(|t| {
            let (face, ti, tj) = (
                t / (per_side * per_side),
                t % per_side,
                (t / per_side) % per_side,
            );
            let b = (face * blocks + tj / block) * blocks + ti / block;
            let (_, centre, radius) = tile_cone(t, size);
            let mut runs: Vec<[u32; 2]> = Vec::new();
            for &k in &block_lists[b as usize] {
                if !keeps(centre, radius, k as usize) {
                    continue;
                }
                push_run(&mut runs, k, k + 1);
            }
            runs
        })
        .collect();
    collect_runs(per_tile)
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

    #[test]
    fn ring_rest_holds_every_rows_antiderivative() {
        // Each row's prefix sums are the sum of the differences up to it; the last row's
        // and the totals are stored as themselves (the walk's ends).
        let n = 8usize;
        let mut rest = Cubemap::new(n as u32);
        for (k, t) in rest.texels.iter_mut().enumerate() {
            let v = ((k * 7919) % 97) as f32 * 0.25 + 1.0;
            *t = [v, 2.0 * v, 0.5 * v];
        }
        let table = ring_rest(&rest);
        let block = ring_block(n);
        assert_eq!(table.len(), 12 * block);
        let stride = n + 1;
        for copy in 0..12 {
            let (f, transposed) = (copy % 6, copy >= 6);
            let t = &table[copy * block..(copy + 1) * block];
            let mut prefix = vec![[0.0f64; 4]; stride];
            for j in 0..n {
                for x in 0..=n {
                    for c in 0..4 {
                        prefix[x][c] += f64::from(t[j * stride + x][c]);
                    }
                }
                // P_j(x) from the texels, weighted as the walk reads them.
                let mut want = [0.0f64; 4];
                for x in 0..=n {
                    for c in 0..4 {
                        let got = prefix[x][c];
                        assert!((got - want[c]).abs() <= 1e-5 * want[c].abs().max(1.0));
                    }
                    if j == n - 1 {
                        for c in 0..4 {
                            let last = f64::from(t[n * stride + x][c]);
                            assert!((last - want[c]).abs() <= 1e-5 * want[c].abs().max(1.0));
                        }
                    }
                    if x < n {
                        let (i, jj) = if transposed { (j, x) } else { (x, j) };
                        let coord = |k: usize| 2.0 * (k as f64 + 0.5) / n as f64 - 1.0;
                        let w = 1.0 / (1.0 + coord(i).powi(2) + coord(jj).powi(2));
                        let v = rest.texels[(f * n + jj) * n + i].map(f64::from);
                        for c in 0..3 {
                            want[c] += v[c] * w;
                        }
                        want[3] += w;
                    }
                }
                for c in 0..4 {
                    let total = f64::from(t[(n + 1) * stride + j][c]);
                    assert!((total - want[c]).abs() <= 1e-5 * want[c].abs());
                }
            }
        }
    }
}

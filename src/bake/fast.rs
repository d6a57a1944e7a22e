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

use crate::bake::plan::SpecularPlan;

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

impl Preset {
    /// (near texels per lobe radius, cone radius in lobe radii, far/near size ratio).
    fn knobs(self) -> (f64, f64, u32) {
        match self {
            Preset::Draft => (2.0, 3.0, 4),
            Preset::Default => (4.0, 4.0, 4),
            Preset::High => (8.0, 6.0, 2),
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
}

impl FastPlan {
    /// Chooses the sources of every level. The lobe radius of a mip is taken as 2 alpha
    /// in l (the half-vector's 1/25-of-peak angle is ~ 2.2 alpha / 2 for small alpha).
    #[must_use]
    pub fn new(spec: &SpecularPlan, preset: Preset) -> Self {
        let (per_lobe, cone_lobes, far_ratio) = preset.knobs();
        let top = spec.levels[0].size.max(8);
        let levels: Vec<FastLevel> = spec
            .levels
            .iter()
            .map(|l| {
                let lobe = 2.0 * l.alpha.max(1e-4);
                // A cube texel spans ~ (pi/2) / n radians.
                let want = (std::f64::consts::FRAC_PI_2 * per_lobe / lobe).ceil() as u32;
                let near = want.next_power_of_two().clamp(8, top);
                let cone = cone_lobes * lobe;
                let (cone_cos, far) = if cone >= std::f64::consts::FRAC_PI_2 {
                    (-1.0, near)
                } else {
                    (cone.cos(), (near / far_ratio).max(8).min(near))
                };
                FastLevel {
                    near_size: near,
                    far_size: far,
                    cone_cos,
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
            sun_ratio: 32.0,
            max_sun_texels: 4096,
        }
    }
}

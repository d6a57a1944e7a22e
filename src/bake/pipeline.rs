//! The bake: settings, what to produce, and the computation of every product in memory
//! (writing them is `io::write_bake`).

use crate::backend::cpu::{reference, specular};
use crate::backend::gpu::specular as gpu_specular;
use crate::backend::gpu::GpuContext;
use crate::bake::fast::{FastKnobs, FastPlan, Preset};
use crate::bake::lut::{LutPlan, LutVariant};
use crate::bake::plan::{RoughnessMapping, SpecularLevel, SpecularPlan};
use crate::io::ktx2::KtxFormat;
use crate::texture::{BrdfLut, Cubemap, Equirect};
use crate::{Error, Result};
use std::str::FromStr;
use std::time::Instant;

/// One thing `bake` can produce.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Output {
    /// specular.ktx2
    Specular,
    /// irradiance.ktx2
    Irradiance,
    /// sh9.json
    Sh,
    /// brdf_schlick.{png,ktx2}, brdf_smith.{png,ktx2}
    Lut,
    /// ibl.gltf.json, ibl.x3d
    Manifest,
}

impl Output {
    /// Every output, in `--outputs` order.
    pub const ALL: [Output; 5] = [
        Output::Specular,
        Output::Irradiance,
        Output::Sh,
        Output::Lut,
        Output::Manifest,
    ];

    /// The `--outputs` name.
    #[must_use]
    pub fn name(self) -> &'static str {
        ["specular", "irradiance", "sh", "lut", "manifest"][self as usize]
    }
}

/// A set of outputs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputSet(pub std::collections::BTreeSet<Output>);

impl OutputSet {
    /// Whether `o` is asked for.
    #[must_use]
    pub fn has(&self, o: Output) -> bool {
        self.0.contains(&o)
    }
}

impl FromStr for OutputSet {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let mut set = std::collections::BTreeSet::new();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let o = Output::ALL.into_iter().find(|o| o.name() == part).ok_or_else(|| {
                Error::invalid("--outputs", part, "expected a comma-separated list of specular, irradiance, sh, lut, manifest")
            })?;
            set.insert(o);
        }
        if set.is_empty() {
            return Err(Error::invalid("--outputs", s, "names no output"));
        }
        Ok(OutputSet(set))
    }
}

/// How the integrals are evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Quality {
    /// The fast path with one of its presets (`bake::fast`).
    Fast(Preset),
    /// The fast path with explicit knobs (`iblbake bench`).
    Custom(FastKnobs),
    /// f64 brute force over every probe texel (`backend::cpu::reference`).
    Reference,
}

impl Quality {
    /// Name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Quality::Fast(p) => p.name(),
            Quality::Custom(_) => "custom",
            Quality::Reference => "reference",
        }
    }

    /// The fast path's knobs; `None` for the reference.
    #[must_use]
    pub fn knobs(self) -> Option<FastKnobs> {
        match self {
            Quality::Fast(p) => Some(p.knobs()),
            Quality::Custom(k) => Some(k),
            Quality::Reference => None,
        }
    }
}

impl FromStr for Quality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "reference" => Ok(Quality::Reference),
            "draft" => Ok(Quality::Fast(Preset::Draft)),
            "default" => Ok(Quality::Fast(Preset::Default)),
            "high" => Ok(Quality::Fast(Preset::High)),
            _ => Err(Error::invalid(
                "--quality",
                s,
                "expected draft, default, high or reference",
            )),
        }
    }
}

/// Everything that decides the bake's result.
#[derive(Clone, Debug)]
pub struct BakeSettings {
    /// Specular level-0 face size.
    pub face_size: u32,
    /// Smallest specular face.
    pub min_face: u32,
    /// Irradiance face size.
    pub irradiance_size: u32,
    /// Roughness per mip.
    pub mapping: RoughnessMapping,
    /// Cube pixel format.
    pub format: KtxFormat,
    /// What to produce.
    pub outputs: OutputSet,
    /// How.
    pub quality: Quality,
    /// Replace NaN / Inf instead of failing.
    pub sanitize: bool,
    /// The backend that computes it, for the metadata ("cpu", or "gpu: " and the adapter).
    pub backend: String,
}

impl BakeSettings {
    /// The settings as one line for metadata and manifests.
    #[must_use]
    pub fn describe(&self) -> String {
        let outs: Vec<_> = self.outputs.0.iter().map(|o| o.name()).collect();
        format!(
            "size={} min-face={} irradiance-size={} roughness-map={} format={} quality={}{} sanitize={} outputs={}",
            self.face_size,
            self.min_face,
            self.irradiance_size,
            self.mapping,
            self.format.name(),
            self.quality.name(),
            match self.quality {
                Quality::Custom(k) => format!("({k})"),
                _ => String::new(),
            },
            self.sanitize,
            outs.join(",")
        )
    }
}

/// What the bake computed.
#[derive(Clone, Debug, Default)]
pub struct BakeProducts {
    /// Specular mips, level 0 first.
    pub specular: Vec<Cubemap>,
    /// The irradiance cube.
    pub irradiance: Option<Cubemap>,
    /// SH9 irradiance coefficients (contract basis), RGB.
    pub sh9: Option<[[f64; 3]; 9]>,
    /// The two LUTs (Schlick, Smith).
    pub luts: Vec<BrdfLut>,
    /// (stage, seconds).
    pub stage_seconds: Vec<(String, f64)>,
}

/// Largest brute-force work (sample evaluations) the reference accepts, about a few
/// minutes on 2 cores.
pub const REFERENCE_BUDGET: f64 = 2e10;

fn check_reference_budget(
    probe: &Equirect,
    settings: &BakeSettings,
    plan: &SpecularPlan,
) -> Result<()> {
    let outs = &settings.outputs;
    let texels = f64::from(probe.width) * f64::from(probe.height);
    let mut work = 0.0;
    if outs.has(Output::Specular) {
        for l in &plan.levels[1..] {
            let sub = ((2.0 * std::f64::consts::PI / f64::from(probe.height) / l.alpha.max(1e-6))
                .ceil())
            .clamp(1.0, 16.0);
            work += 6.0 * f64::from(l.size).powi(2) * texels * sub * sub;
        }
    }
    if outs.has(Output::Irradiance) {
        work += 6.0 * f64::from(settings.irradiance_size).powi(2) * texels;
    }
    if work > REFERENCE_BUDGET {
        return Err(Error::invalid(
            "--quality",
            "reference",
            format!(
                "the brute-force reference needs ~{work:.1e} evaluations for a {}x{} probe into a {} cube (limit {REFERENCE_BUDGET:.0e}); use a smaller probe or --size",
                probe.width, probe.height, settings.face_size
            ),
        ));
    }
    Ok(())
}

/// Computes every asked-for product of a prepared probe; `progress` hears the name of
/// each stage (and specular mip) as it completes; `lut_source` provides each LUT (built
/// with `backend::cpu::brdf_lut::brdf_lut`, or from a cache of its results).
///
/// # Errors
/// [`Error::InvalidParameter`] for inconsistent sizes, or a reference bake too large to
/// finish in minutes (with the estimate).
pub fn compute(
    probe: &Equirect,
    settings: &BakeSettings,
    plan: &SpecularPlan,
    progress: &dyn Fn(&str),
    lut_source: &dyn Fn(&LutPlan) -> BrdfLut,
    gpu: Option<&GpuContext>,
) -> Result<BakeProducts> {
    let outs = &settings.outputs;
    let mut p = BakeProducts::default();
    let mut stages = Vec::new();
    let mut timed = |name: &str, t: Instant| {
        progress(name);
        stages.push((name.to_string(), t.elapsed().as_secs_f64()));
    };
    // Level 0 is the area resample of the full probe for every quality; the stages that
    // differ by quality are the levels >= 1 and the irradiance.
    let specular_chain = |timed: &mut dyn FnMut(&str, Instant),
                          level0: Option<Cubemap>,
                          level_fn: &dyn Fn(usize, &SpecularLevel) -> Result<Cubemap>|
     -> Result<Vec<Cubemap>> {
        let t = Instant::now();
        let mut cubes =
            vec![level0.unwrap_or_else(|| reference::area_resample(probe, settings.face_size))];
        timed("specular level 0 (area resample)", t);
        for (m, level) in plan.levels.iter().enumerate().skip(1) {
            let t = Instant::now();
            cubes.push(level_fn(m, level)?);
            timed(
                &format!("specular level {m} (r = {:.3})", level.perceptual_roughness),
                t,
            );
        }
        Ok(cubes)
    };
    match settings.quality {
        Quality::Reference => {
            check_reference_budget(probe, settings, plan)?;
            if outs.has(Output::Specular) {
                p.specular = specular_chain(&mut timed, None, &|_, level| {
                    Ok(reference::specular(probe, level))
                })?;
            }
            if outs.has(Output::Irradiance) {
                let t = Instant::now();
                p.irradiance = Some(reference::irradiance(probe, settings.irradiance_size));
                timed("irradiance", t);
            }
        }
        Quality::Fast(_) | Quality::Custom(_)
            if outs.has(Output::Specular) || outs.has(Output::Irradiance) =>
        {
            let knobs = settings.quality.knobs().unwrap_or(Preset::Default.knobs());
            let fast = FastPlan::with_knobs(plan, knobs);
            let t = Instant::now();
            let (sparse, sun) = specular::split_sun(probe, &fast);
            // One pass of sub-cell lookups gives both the output's level 0 (the whole
            // probe) and the source (the probe without the sparse set), at the level-0
            // size when specular is asked for; the source pyramid is merged down from it.
            let top = if outs.has(Output::Specular) {
                settings.face_size
            } else {
                fast.source_size
            };
            let (level0, rest) = match gpu {
                Some(ctx) => crate::backend::gpu::resample::area_resample_masked(
                    ctx,
                    probe,
                    top,
                    Some(&sparse),
                    fast.area,
                )?,
                None => reference::area_resample_masked(probe, top, Some(&sparse), fast.area),
            };
            let pyramid = specular::SourcePyramid::from_cube(
                &rest.unwrap_or_else(|| Cubemap::new(top)),
                fast.source_size,
            );
            timed(
                &format!(
                    "level 0 and source pyramid ({} sparse bright texels)",
                    sun.len()
                ),
                t,
            );
            // The GPU's resident copy of the sources, uploaded once for every mip.
            let resident = match gpu {
                Some(ctx) => {
                    let t = Instant::now();
                    let r = gpu_specular::GpuSources::new(ctx, &pyramid, &sun)?;
                    timed("gpu upload", t);
                    Some((ctx, r))
                }
                None => None,
            };
            if outs.has(Output::Specular) {
                p.specular =
                    specular_chain(&mut timed, Some(level0), &|m, level| match &resident {
                        Some((ctx, r)) => {
                            gpu_specular::prefilter_level(ctx, r, &pyramid, level, &fast.levels[m])
                        }
                        None => Ok(specular::prefilter_level(
                            &pyramid,
                            &sun,
                            level,
                            &fast.levels[m],
                        )),
                    })?;
            }
            if outs.has(Output::Irradiance) {
                let t = Instant::now();
                p.irradiance = Some(match &resident {
                    Some((ctx, r)) => {
                        gpu_specular::irradiance(ctx, r, &pyramid, settings.irradiance_size, &fast)?
                    }
                    None => specular::irradiance(&pyramid, &sun, settings.irradiance_size, &fast),
                });
                timed("irradiance", t);
            }
        }
        Quality::Fast(_) | Quality::Custom(_) => {}
    }
    if outs.has(Output::Sh) || outs.has(Output::Manifest) {
        let t = Instant::now();
        p.sh9 = Some(match gpu {
            Some(ctx) if settings.quality != Quality::Reference => {
                crate::backend::gpu::sh9::sh9_exact(ctx, probe)?
            }
            _ => reference::sh9_exact(probe),
        });
        timed("sh9", t);
    }
    if outs.has(Output::Lut) {
        for variant in [LutVariant::Schlick, LutVariant::Smith] {
            let t = Instant::now();
            let plan = LutPlan::new(
                crate::bake::lut::DEFAULT_SIZE,
                crate::bake::lut::DEFAULT_SIZE,
                variant,
            )?;
            p.luts.push(lut_source(&plan));
            timed(&format!("lut {variant}"), t);
        }
    }
    p.stage_seconds = stages;
    Ok(p)
}

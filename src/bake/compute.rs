//! The computation of every asked-for product in memory, stage by stage, on the opened
//! backend (writing them is `bake::write`).

use crate::backend::cpu::reference;
use crate::backend::Backend;
use crate::bake::probe_stages;
use crate::bake::stage::{Stage, StageClock};
use crate::plan::lut::LutPlan;
use crate::plan::settings::{BakeSettings, Output, Quality};
use crate::texture::{BrdfLut, Cubemap, ProbeRef};
use crate::Result;

/// What the bake computed.
#[derive(Clone, Debug, Default)]
pub struct BakeProducts {
    /// Specular mips, level 0 first.
    pub specular: Vec<Cubemap>,
    /// The irradiance cube.
    pub irradiance: Option<Cubemap>,
    /// SH9 irradiance coefficients (contract basis), RGB.
    pub sh9: Option<[[f64; 3]; 9]>,
    /// The LUTs of `settings.luts`, in order.
    pub luts: Vec<BrdfLut>,
    /// Charlie (sheen) mips, level 0 first (`plan::charlie`).
    pub charlie: Vec<Cubemap>,
    /// The Charlie LUT of `settings.charlie_lut`.
    pub charlie_lut: Option<BrdfLut>,
}

/// The mip above a Charlie mip that no material reads, when no exact mip lies above
/// it: the nearest 2x upsample of the mip below (each texel repeated 2 x 2).
fn upsample(below: &Cubemap) -> Cubemap {
    let n = below.size * 2;
    let mut out = Cubemap::new(n);
    for face in crate::math::direction::CubeFace::ALL {
        for j in 0..n {
            for i in 0..n {
                let k = out.index(face, i, j);
                out.texels[k] = below.get(face, i / 2, j / 2);
            }
        }
    }
    out
}

/// The Charlie chain: the exact mips by `level_fn`, the mips below an exact one filled
/// with the 2 x 2 mean of the mip above, the mips above the first exact one with the
/// nearest upsample of the mip below; every mip reported as a stage when it is made.
fn charlie_chain(
    settings: &BakeSettings,
    clock: &mut StageClock<'_>,
    level_fn: &mut dyn FnMut(usize) -> Result<Cubemap>,
) -> Result<Vec<Cubemap>> {
    let levels = &settings.plan.levels;
    let first = (0..levels.len())
        .find(|&m| settings.is_charlie_exact(m))
        .unwrap_or(0);
    let mut cubes: Vec<Option<Cubemap>> = vec![None; levels.len()];
    let report = |clock: &mut StageClock<'_>, m: usize| {
        clock.done(Stage::Charlie {
            level: m,
            r: levels[m].perceptual_roughness,
        });
    };
    for m in first..levels.len() {
        cubes[m] = Some(if m == first || settings.is_charlie_exact(m) {
            level_fn(m)?
        } else {
            fill(cubes[m - 1].as_ref().unwrap_or(&Cubemap::new(1)))
        });
        report(clock, m);
    }
    // The mips above the first exact one, after it (they are made from it).
    for m in (0..first).rev() {
        cubes[m] = Some(upsample(cubes[m + 1].as_ref().unwrap_or(&Cubemap::new(1))));
        report(clock, m);
    }
    let cubes: Vec<Cubemap> = cubes.into_iter().flatten().collect();
    Ok(cubes)
}

/// The cheap fill of a specular mip no material reads (a scene-aware bake,
/// `plan::scene`): the 2 x 2 mean of the level above, so the chain keeps its length,
/// sizes and mapping at a cost of one pass over the level above.
fn fill(above: &Cubemap) -> Cubemap {
    above.downsample()
}

/// The specular chain from its level 0: each exact mip by `level_fn` (mip index and
/// level), the others filled from the mip above; every mip reported as a stage.
fn chain(
    settings: &BakeSettings,
    level0: Cubemap,
    clock: &mut StageClock<'_>,
    level_fn: &mut dyn FnMut(usize, &crate::plan::specular::SpecularLevel) -> Result<Cubemap>,
) -> Result<Vec<Cubemap>> {
    let mut cubes = vec![level0];
    clock.done(Stage::Specular { level: 0, r: 0.0 });
    for (m, level) in settings.plan.levels.iter().enumerate().skip(1) {
        let cube = if settings.is_exact(m) {
            level_fn(m, level)?
        } else {
            fill(&cubes[m - 1])
        };
        cubes.push(cube);
        clock.done(Stage::Specular {
            level: m,
            r: level.perceptual_roughness,
        });
    }
    Ok(cubes)
}

/// Computes every asked-for product of a prepared probe on `backend`; `clock` times and
/// reports each stage as it completes; `lut_source` provides each LUT (built, or from a
/// cache of the CPU kernel's results, so a bake's bytes never depend on the backend).
///
/// # Errors
/// [`crate::Error::InvalidParameter`] for a reference bake too large to finish in
/// minutes (with the estimate), or of a cube probe; [`crate::Error::Gpu`] if the device
/// fails.
pub fn compute<'a>(
    probe: impl Into<ProbeRef<'a>>,
    settings: &BakeSettings,
    backend: &Backend,
    lut_source: &dyn Fn(&LutPlan) -> BrdfLut,
    clock: &mut StageClock<'_>,
) -> Result<BakeProducts> {
    let any = probe.into();
    let outs = &settings.outputs;
    let mut p = BakeProducts::default();
    match (settings.quality, &settings.fast) {
        (Quality::Reference, _) => {
            let ProbeRef::Equirect(probe) = any else {
                return Err(crate::Error::invalid(
                    "--quality",
                    "reference",
                    "the brute-force reference takes an equirect probe; a cube's level 0 is exact on the fast path",
                ));
            };
            settings.check_reference_budget(probe.width, probe.height)?;
            if outs.has(Output::Specular) {
                // The reference's level 0: 16 chords per edge everywhere, and the refined
                // rules near the bright texels (the default preset's sparse set), as the
                // bench's level-0 reference.
                let fast = crate::plan::fast::FastPlan::new(
                    &settings.plan,
                    crate::plan::fast::Preset::Default,
                );
                let (mask, _) = crate::plan::source::split_sun(probe, &fast.bright);
                let (level0, _) = reference::area_resample_masked(
                    probe,
                    settings.face_size,
                    Some(&mask),
                    crate::plan::fast::AreaRule::FINE,
                );
                p.specular = chain(settings, level0, clock, &mut |_, level| {
                    Ok(reference::specular(probe, level))
                })?;
            }
            if outs.has(Output::Irradiance) {
                p.irradiance = Some(reference::irradiance(probe, settings.irradiance_size));
                clock.done(Stage::Irradiance);
            }
        }
        (_, Some(fast)) => {
            let (sparse, sun) = probe_stages::split_sun(any, &fast.bright);
            // One pass of footprint lookups gives both the output's level 0 (the whole
            // probe) and the source (the probe without the sparse set), at the level-0
            // size when specular is asked for; the source pyramid is merged down from it.
            let top = if outs.has(Output::Specular) || outs.has(Output::Charlie) {
                settings.face_size
            } else {
                fast.source_size
            };
            let (level0, rest) =
                probe_stages::level0_and_source(backend, any, top, Some(&sparse), fast.area)?;
            // Given a mask, the resample returns the rest.
            let rest = rest.unwrap_or_else(|| Cubemap::new(top));
            // Charlie mip 0's exact part: the level-0 texels the sparse set reaches.
            let cells = if outs.has(Output::Charlie) {
                crate::plan::charlie::ring_cells(&level0, &rest)
            } else {
                Vec::new()
            };
            let pyramid = crate::plan::source::SourcePyramid::from_cube(&rest, fast.source_size);
            let tree = crate::plan::sparse::SparseTree::new(&sun);
            clock.done(Stage::Level0AndSource { sparse: sun.len() });
            let sources = backend.sources(&pyramid, &sun, &tree)?;
            if backend.uploads() {
                clock.done(Stage::Upload);
            }
            if outs.has(Output::Specular) {
                p.specular = chain(settings, level0, clock, &mut |m, level| {
                    backend.prefilter_level(&sources, level, &fast.levels[m])
                })?;
            }
            if outs.has(Output::Charlie) {
                let sizes = pyramid.sizes();
                let plan = crate::plan::charlie::CharliePlan::new(
                    &settings.plan,
                    sizes[0],
                    sizes.len(),
                    fast.ring_tolerance,
                    fast.aggregate,
                );
                let charlie = charlie_chain(settings, clock, &mut |m| {
                    backend.charlie_level(&sources, &rest, &cells, &plan.levels[m])
                })?;
                p.charlie = charlie;
            }
            if outs.has(Output::Irradiance) {
                p.irradiance =
                    Some(backend.irradiance(&sources, settings.irradiance_size, fast)?);
                clock.done(Stage::Irradiance);
            }
        }
        (_, None) => {}
    }
    if settings.needs_sh9() {
        p.sh9 = Some(probe_stages::sh9(backend, any)?);
        clock.done(Stage::Sh9);
    }
    for plan in &settings.luts {
        p.luts.push(lut_source(plan));
        clock.done(Stage::Lut(plan.variant));
    }
    if let Some(plan) = &settings.charlie_lut {
        p.charlie_lut = Some(lut_source(plan));
        clock.done(Stage::Lut(plan.variant));
    }
    Ok(p)
}

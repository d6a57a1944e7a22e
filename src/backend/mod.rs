//! Backends run the plan's kernels. The CPU backend (rayon) is the reference; the GPU
//! backend (wgpu compute, feature `gpu`) runs the same plan and is tested for agreement
//! with it. The opened backend is a value, [`Backend`], with one method per stage;
//! [`select`] is the policy that picks it.

pub mod cpu;
#[cfg(feature = "gpu")]
pub mod gpu;

use crate::plan::charlie::{CharlieLevel, CharliePart, RingCell, RingWalk};
use crate::plan::fast::{AreaRule, FastLevel, FastPlan, KernelCut};
use crate::plan::lut::LutPlan;
use crate::plan::settings::Quality;
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::plan::sparse::SparseTree;
use crate::plan::specular::SpecularLevel;
use crate::texture::{BrdfLut, Cubemap, Equirect};
use crate::{Error, Result};

/// Which backend a bake asks for (`--backend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BackendChoice {
    /// A hardware GPU adapter when one opens, else the CPU.
    Auto,
    /// The CPU.
    Cpu,
    /// A GPU adapter (a software one included), or an error.
    Gpu,
}

/// An opened backend.
#[derive(Debug)]
pub enum Backend {
    /// rayon + glam on this machine's cores.
    Cpu,
    /// wgpu compute on an adapter.
    #[cfg(feature = "gpu")]
    Gpu(Box<gpu::GpuContext>),
}

/// The backend as `--json` reports it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct BackendLabel {
    /// "cpu" or "gpu".
    pub kind: &'static str,
    /// The adapter, for the GPU.
    #[cfg(feature = "gpu")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adapter: Option<gpu::AdapterDescription>,
}

/// The sources of the specular and irradiance stages as a backend holds them: the CPU
/// reads the shared plan's pyramid and sparse set, the GPU also keeps a resident copy,
/// uploaded once for every mip.
pub struct Sources<'a> {
    /// The box-filtered source pyramid (the probe without the sparse set).
    pub pyramid: &'a SourcePyramid,
    /// The sparse bright set, each texel split as the plan's `BrightRule::split` says
    /// (the Charlie kernels read it whole).
    pub sun: &'a SourceSet,
    /// The same set as a tree (`plan::sparse`): what the specular and irradiance kernels
    /// sum.
    pub sparse: &'a SparseTree,
    #[cfg(feature = "gpu")]
    resident: Option<gpu::specular::GpuSources>,
}

/// What [`select`] decided, and the one info line that says why when it fell back.
#[derive(Debug)]
pub struct Selection {
    /// The backend to bake on.
    pub backend: Backend,
    /// Why `auto` fell back to the CPU (for an info line when the choice was explicit
    /// or stderr is a terminal; a build system running the default sees nothing).
    pub notice: Option<String>,
}

/// The selection policy: `cpu` is the CPU; `auto` takes a hardware GPU adapter and
/// otherwise the CPU, also when the only adapter is a software rasteriser (lavapipe,
/// WARP: slower than the CPU backend itself); `gpu` takes whatever opens. The reference
/// quality always runs on the CPU (f64).
///
/// # Errors
/// [`Error::Gpu`] for `gpu` without an adapter (saying what was tried), or with
/// `--quality reference`.
pub fn select(choice: BackendChoice, quality: Quality) -> Result<Selection> {
    let cpu = |notice: Option<String>| {
        Ok(Selection {
            backend: Backend::Cpu,
            notice,
        })
    };
    if choice == BackendChoice::Cpu {
        return cpu(None);
    }
    if quality == Quality::Reference {
        if choice == BackendChoice::Gpu {
            return Err(Error::Gpu {
                reason: "--quality reference runs on the CPU only (f64); use --backend cpu or auto"
                    .into(),
            });
        }
        return cpu(None);
    }
    #[cfg(feature = "gpu")]
    {
        let opened = if choice == BackendChoice::Auto {
            gpu::GpuContext::open_hardware()
        } else {
            gpu::GpuContext::open().map(Ok)
        };
        match opened {
            Ok(Err(name)) => cpu(Some(format!(
                "baking on the CPU: the only GPU adapter, {name}, is a software rasteriser (use --backend gpu to force it)"
            ))),
            Ok(Ok(ctx)) => Ok(Selection {
                backend: Backend::Gpu(Box::new(ctx)),
                notice: None,
            }),
            Err(e) if choice == BackendChoice::Auto => cpu(Some(format!("baking on the CPU: {e}"))),
            Err(e) => Err(e),
        }
    }
    #[cfg(not(feature = "gpu"))]
    {
        let why = "this build has no GPU backend (built without the `gpu` feature)";
        if choice == BackendChoice::Gpu {
            return Err(Error::Gpu { reason: why.into() });
        }
        cpu(Some(format!("baking on the CPU: {why}")))
    }
}

impl Backend {
    /// "cpu", or "gpu: " and the adapter: the `iblbake.backend` metadata.
    #[must_use]
    pub fn label(&self) -> String {
        match self {
            Backend::Cpu => "cpu".into(),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => format!("gpu: {}", ctx.adapter),
        }
    }

    /// The backend for `--json`.
    #[must_use]
    pub fn describe(&self) -> BackendLabel {
        match self {
            Backend::Cpu => BackendLabel {
                kind: "cpu",
                #[cfg(feature = "gpu")]
                adapter: None,
            },
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => BackendLabel {
                kind: "gpu",
                adapter: Some(ctx.adapter.clone()),
            },
        }
    }

    /// Whether this backend uploads its sources (a stage of its own).
    #[must_use]
    pub fn uploads(&self) -> bool {
        !matches!(self, Backend::Cpu)
    }

    /// Level 0 (the box resample of the whole probe) and, in the same pass, the source
    /// (the probe with the `sparse` texels black; `None` without a mask), at face `size`.
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails.
    pub fn area_resample_masked(
        &self,
        probe: &Equirect,
        size: u32,
        sparse: Option<&[bool]>,
        rule: AreaRule,
    ) -> Result<(Cubemap, Option<Cubemap>)> {
        match self {
            Backend::Cpu => Ok(cpu::resample::area_resample_masked(
                probe, size, sparse, rule,
            )),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => {
                let Some(mut part) =
                    gpu::resample::area_resample_masked(ctx, probe, size, sparse, rule)?
                else {
                    // A case the kernel does not take: the CPU twin, with the same result.
                    return Ok(cpu::resample::area_resample_masked(
                        probe, size, sparse, rule,
                    ));
                };
                // The polar texels the kernel leaves, by the CPU twin.
                let rest = cpu::resample::area_resample_at(probe, size, sparse, rule, &part.polar);
                for (&k, (f, r)) in part.polar.iter().zip(rest) {
                    part.level0.texels[k as usize] = f;
                    part.source.texels[k as usize] = r;
                }
                Ok((part.level0, sparse.map(|_| part.source)))
            }
        }
    }

    /// The sources of the specular and irradiance stages (uploaded once on the GPU).
    ///
    /// # Errors
    /// [`Error::Gpu`] if a buffer exceeds the adapter's limits.
    pub fn sources<'a>(
        &self,
        pyramid: &'a SourcePyramid,
        sun: &'a SourceSet,
        sparse: &'a SparseTree,
    ) -> Result<Sources<'a>> {
        Ok(Sources {
            pyramid,
            sun,
            #[cfg(feature = "gpu")]
            resident: match self {
                Backend::Cpu => None,
                Backend::Gpu(ctx) => {
                    Some(gpu::specular::GpuSources::new(ctx, pyramid, sun, sparse)?)
                }
            },
            sparse,
        })
    }

    /// One specular mip >= 1.
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails or a limit is exceeded.
    pub fn prefilter_level(
        &self,
        src: &Sources<'_>,
        level: &SpecularLevel,
        fast: &FastLevel,
    ) -> Result<Cubemap> {
        // Where the lobe spans many texels of a smaller face, the kernel runs there and
        // the mip is interpolated (`plan::fast::upsample_from`), on either backend.
        if let Some(n) = fast.upsample_from {
            let coarse = SpecularLevel { size: n, ..*level };
            return Ok(self
                .prefilter_kernel(src, &coarse, fast)?
                .upsample_smooth(level.size));
        }
        self.prefilter_kernel(src, level, fast)
    }

    /// [`Backend::prefilter_level`]'s kernel at the level's own face size.
    fn prefilter_kernel(
        &self,
        src: &Sources<'_>,
        level: &SpecularLevel,
        fast: &FastLevel,
    ) -> Result<Cubemap> {
        let cut = KernelCut::specular(level, fast, src.pyramid, src.sparse);
        self.sum_certified(src, cut, level.alpha, fast.tolerance)
    }

    /// One mip of the Charlie (sheen) cube (`plan::charlie`): mips >= 1 from the
    /// sources, mip 0 (the ring limit) from `rest` (the probe without the sparse set,
    /// box-filtered at the chain's top face) and the sparse set's ring `cells`.
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails or a limit is exceeded.
    pub fn charlie_level(
        &self,
        src: &Sources<'_>,
        rest: &Cubemap,
        cells: &[RingCell],
        level: &CharlieLevel,
    ) -> Result<Cubemap> {
        let mut rest_part: Option<Cubemap> = None;
        let mut sun_part: Option<Cubemap> = None;
        // Mip 0's walk table, once for every pass and list of the mip.
        let walk = level.is_ring().then(|| RingWalk::new(rest));
        for (pass, part) in level.passes() {
            if part == CharliePart::Sun && src.sun.is_empty() && cells.is_empty() {
                continue;
            }
            let cube = self.charlie_pass(src, walk.as_ref(), cells, &pass, part)?;
            let cube = if cube.size < level.size {
                cube.upsample_smooth(level.size)
            } else {
                cube
            };
            if part == CharliePart::Sun {
                sun_part = Some(cube);
            } else {
                rest_part = Some(cube);
            }
        }
        let add = |a: &mut [f32; 3], b: [f32; 3]| {
            for c in 0..3 {
                a[c] += b[c];
            }
        };
        let mut out = rest_part.unwrap_or_else(|| Cubemap::new(level.size));
        // Mip 0 walked coarser keeps its upsampled rest for the check below.
        let split_ring = level.is_ring() && level.rest_size < level.size;
        let coarse_rest = split_ring.then(|| out.clone());
        if let Some(sun) = &sun_part {
            for (a, b) in out.texels.iter_mut().zip(&sun.texels) {
                add(a, *b);
            }
        }
        // Mip 0 walked coarser: a check texel in every cell walked at full size, then
        // every texel of the cells where they disagree and of their neighbours
        // (`plan::charlie::failed_tiles`).
        if let (Some(coarse_rest), Some(walk)) = (&coarse_rest, &walk) {
            let ring_list = |list: &[u32]| -> Result<Vec<[f32; 3]>> {
                Ok(match self {
                    Backend::Cpu => cpu::charlie::ring_list(walk, level, list),
                    #[cfg(feature = "gpu")]
                    Backend::Gpu(ctx) => {
                        gpu::charlie::ring_list(ctx, src.resident()?, walk, level, list)?
                    }
                })
            };
            let checks = crate::plan::charlie::check_texels(level.size, level.rest_size);
            let fine = ring_list(&checks)?;
            let again = crate::plan::charlie::failed_tiles(
                &checks,
                &fine,
                coarse_rest,
                &out,
                level.tolerance,
            );
            let fine_again = ring_list(&again)?;
            for (&k, v) in checks.iter().zip(fine).chain(again.iter().zip(fine_again)) {
                let mut t = v;
                if let Some(sun) = &sun_part {
                    add(&mut t, sun.texels[k as usize]);
                }
                out.texels[k as usize] = t;
            }
        }
        Ok(out)
    }

    /// One kernel pass of [`Backend::charlie_level`].
    fn charlie_pass(
        &self,
        src: &Sources<'_>,
        walk: Option<&RingWalk>,
        cells: &[RingCell],
        level: &CharlieLevel,
        part: CharliePart,
    ) -> Result<Cubemap> {
        match self {
            Backend::Cpu => Ok(cpu::charlie::prefilter_charlie(
                src.pyramid,
                src.sun,
                src.sparse,
                walk,
                cells,
                level,
                part,
            )),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => gpu::charlie::prefilter_charlie(
                ctx,
                src.resident()?,
                src.pyramid,
                src.sparse,
                walk,
                cells,
                level,
                part,
            ),
        }
    }

    /// The irradiance cube of face `size`.
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails or a limit is exceeded.
    pub fn irradiance(&self, src: &Sources<'_>, size: u32, plan: &FastPlan) -> Result<Cubemap> {
        let cut = KernelCut::irradiance(size, plan, src.pyramid, src.sparse);
        self.sum_certified(src, cut, 1.0, plan.tolerance)
    }

    /// [`Backend::sum_cut`], then the certificate (`plan::certify`): the tiles whose
    /// terms exceed their share of `tolerance` against the first sums are summed again
    /// over their refined runs (on the CPU those tiles alone; on the GPU the cube).
    fn sum_certified(
        &self,
        src: &Sources<'_>,
        cut: KernelCut,
        alpha: f64,
        tolerance: f64,
    ) -> Result<Cubemap> {
        let first = self.sum_cut(src, &cut)?;
        if tolerance <= 0.0 {
            return Ok(first);
        }
        let certified = crate::plan::certify::certify(
            src.pyramid,
            &cut.pyramid,
            cut.size,
            alpha,
            &first,
            tolerance,
        );
        if certified.tiles.is_empty() {
            return Ok(first);
        }
        let cut = KernelCut {
            pyramid: certified.runs,
            ..cut
        };
        match self {
            Backend::Cpu => Ok(cpu::specular::sum_cut_tiles(
                src.pyramid,
                src.sparse,
                &cut,
                &certified.tiles,
                first,
            )),
            #[cfg(feature = "gpu")]
            Backend::Gpu(_) => self.sum_cut(src, &cut),
        }
    }

    /// One cube of the fast path: the kernel over `cut`'s runs, on this backend.
    fn sum_cut(&self, src: &Sources<'_>, cut: &KernelCut) -> Result<Cubemap> {
        match self {
            Backend::Cpu => Ok(cpu::specular::sum_cut(src.pyramid, src.sparse, cut)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => gpu::specular::sum_cut(ctx, src.resident()?, cut),
        }
    }

    /// The exact SH9 coefficients (contract basis, cosine convolution and 1/pi applied).
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails.
    pub fn sh9(&self, probe: &Equirect) -> Result<[[f64; 3]; 9]> {
        match self {
            Backend::Cpu => Ok(cpu::sh9::sh9_exact(probe)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => gpu::sh9::sh9_exact(ctx, probe),
        }
    }

    /// A split-sum LUT.
    ///
    /// # Errors
    /// [`Error::Gpu`] if the device fails.
    pub fn brdf_lut(&self, plan: &LutPlan) -> Result<BrdfLut> {
        match self {
            Backend::Cpu => Ok(cpu::brdf_lut::brdf_lut(plan)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(ctx) => gpu::brdf_lut::brdf_lut(ctx, plan),
        }
    }
}

#[cfg(feature = "gpu")]
impl Sources<'_> {
    fn resident(&self) -> Result<&gpu::specular::GpuSources> {
        self.resident.as_ref().ok_or_else(|| Error::Gpu {
            reason: "the sources were prepared for another backend".into(),
        })
    }
}

//! The GPU backend: wgpu compute with the WGSL of `shaders/`, one file per stage with the
//! stem of its CPU twin (`backend::cpu`). Only Vulkan, Metal and DX12 are requested,
//! never GL: on this machine kind the GL backend silently returns wrong data for cube
//! readbacks (`../shared/research/toolchain.md`).
//!
//! Every decision that is not per texel (roughness per mip, the near/far split per
//! tile, the sparse set, the source pyramid) comes from the shared plan
//! (`plan::fast`); the kernels differ from the CPU's only in summation order (one
//! sequential sum per invocation instead of 8 lanes), so they agree to f32 rounding.

pub mod bc6h;
pub mod brdf_lut;
pub mod charlie;
pub mod resample;
pub mod sh9;
pub mod specular;

use crate::{Error, Result};

/// An opened adapter and device.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    /// What was opened.
    pub adapter: AdapterDescription,
    pub(crate) limits: wgpu::Limits,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.adapter)
            .finish_non_exhaustive()
    }
}

/// The adapter, as `--json` and the files' metadata report it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct AdapterDescription {
    /// e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub name: String,
    /// "Vulkan", "Metal" or "Dx12".
    pub backend: String,
    /// Driver name and version.
    pub driver: String,
    /// "Cpu" (a software rasteriser), "DiscreteGpu", ...
    pub device_type: String,
}

impl std::fmt::Display for AdapterDescription {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, {}, {})",
            self.name, self.backend, self.driver, self.device_type
        )
    }
}

/// The backends requested: never GL.
pub const BACKENDS: wgpu::Backends = wgpu::Backends::VULKAN
    .union(wgpu::Backends::METAL)
    .union(wgpu::Backends::DX12);

impl GpuContext {
    /// Opens the first adapter of [`BACKENDS`] (a hardware one preferred).
    ///
    /// # Errors
    /// [`Error::Gpu`] saying what was tried when there is no adapter or no device.
    pub fn open() -> Result<GpuContext> {
        Self::with_device(Self::adapter()?)
    }

    /// [`GpuContext::open`] for `--backend auto`: where the adapter wgpu picks is a
    /// software rasteriser, its name, and no device is opened (creating one is most of
    /// the probe's time on such a machine).
    ///
    /// # Errors
    /// As [`GpuContext::open`].
    pub fn open_hardware() -> Result<std::result::Result<GpuContext, String>> {
        let adapter = Self::adapter()?;
        let info = adapter.get_info();
        if info.device_type == wgpu::DeviceType::Cpu {
            return Ok(Err(info.name));
        }
        Self::with_device(adapter).map(Ok)
    }

    /// The adapter wgpu picks on the backends iblbake uses.
    fn adapter() -> Result<wgpu::Adapter> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = BACKENDS;
        let instance = wgpu::Instance::new(desc);
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| Error::Gpu {
            reason: format!(
                "no adapter on the Vulkan, Metal or DX12 backends ({e}); on Linux install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers libvulkan1` for the software one"
            ),
        })
    }

    /// A device and queue on `adapter`.
    fn with_device(adapter: wgpu::Adapter) -> Result<GpuContext> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut required = wgpu::Limits::downlevel_defaults();
        required.max_storage_buffer_binding_size = limits.max_storage_buffer_binding_size;
        required.max_buffer_size = limits.max_buffer_size;
        required.max_storage_buffers_per_shader_stage = 8;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("iblbake"),
            required_features: wgpu::Features::empty(),
            required_limits: required.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Gpu {
            reason: format!("{}: cannot open a device: {e}", info.name),
        })?;
        Ok(GpuContext {
            device,
            queue,
            adapter: AdapterDescription {
                name: info.name.clone(),
                backend: format!("{:?}", info.backend),
                driver: format!("{} {}", info.driver, info.driver_info)
                    .trim()
                    .to_string(),
                device_type: format!("{:?}", info.device_type),
            },
            limits: required,
        })
    }

    /// Fails unless a binding of `bytes` fits the device.
    pub(crate) fn check_binding(&self, what: &str, bytes: u64) -> Result<()> {
        let limit = self.limits.max_storage_buffer_binding_size;
        if bytes > limit || bytes > self.limits.max_buffer_size {
            return Err(Error::Gpu {
                reason: format!(
                    "{what} needs a {bytes}-byte storage binding, over the adapter's limit of {limit} bytes ({}); use a smaller --size or --backend cpu",
                    self.adapter.name
                ),
            });
        }
        Ok(())
    }
}

/// The WGSL of a stage, with the shared code of `shaders/common/` in front (WGSL has no
/// includes).
#[must_use]
pub fn shader_source(stage: &str) -> Option<String> {
    let common = include_str!("../../../shaders/common/cube.wgsl");
    let body = match stage {
        "specular" => include_str!("../../../shaders/specular.wgsl"),
        "sh9" => include_str!("../../../shaders/sh9.wgsl"),
        "charlie" => include_str!("../../../shaders/charlie.wgsl"),
        "brdf_lut" => include_str!("../../../shaders/brdf_lut.wgsl"),
        "resample" => include_str!("../../../shaders/resample.wgsl"),
        _ => return None,
    };
    Some(format!("{common}\n{body}"))
}

/// Every stage with a shader.
pub const STAGES: [&str; 5] = ["specular", "sh9", "brdf_lut", "resample", "charlie"];

/// The compute pipeline of a stage (entry point `main`, layout from the shader).
pub(crate) fn pipeline(ctx: &GpuContext, stage: &str) -> Result<wgpu::ComputePipeline> {
    let source = shader_source(stage).ok_or_else(|| Error::Gpu {
        reason: format!("no shader for stage {stage}"),
    })?;
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(stage),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(stage),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu {
            reason: format!("{stage}.wgsl: {e}"),
        });
    }
    Ok(pipeline)
}

/// A read-only storage buffer holding `data`.
pub(crate) fn storage<T: bytemuck::Pod>(ctx: &GpuContext, label: &str, data: &[T]) -> wgpu::Buffer {
    use wgpu::util::DeviceExt;
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(data),
            usage: wgpu::BufferUsages::STORAGE,
        })
}

/// A uniform buffer holding `value`.
pub(crate) fn uniform<T: bytemuck::Pod>(ctx: &GpuContext, label: &str, value: &T) -> wgpu::Buffer {
    use wgpu::util::DeviceExt;
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::bytes_of(value),
            usage: wgpu::BufferUsages::UNIFORM,
        })
}

/// A writable storage buffer of `bytes` that can be copied out.
pub(crate) fn output(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// Binds `resources` to bindings 0, 1, ... of group 0 of `pipeline` and records one
/// dispatch of `groups` workgroups.
pub(crate) fn dispatch(
    ctx: &GpuContext,
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    resources: &[wgpu::BindingResource<'_>],
    groups: (u32, u32, u32),
) {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .enumerate()
        .map(|(k, r)| wgpu::BindGroupEntry {
            binding: k as u32,
            resource: r.clone(),
        })
        .collect();
    let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: None,
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind, &[]);
    pass.dispatch_workgroups(groups.0, groups.1, groups.2);
}

/// Copies `bytes` of `src` into a mappable buffer at the end of `encoder`, submits, waits
/// and returns them.
pub(crate) fn submit_and_read(
    ctx: &GpuContext,
    encoder: wgpu::CommandEncoder,
    src: &wgpu::Buffer,
    bytes: u64,
) -> Result<Vec<u8>> {
    Ok(submit_and_read_all(ctx, encoder, &[(src, bytes)])?.remove(0))
}

/// [`submit_and_read`] for several buffers: one submission, one wait.
pub(crate) fn submit_and_read_all(
    ctx: &GpuContext,
    mut encoder: wgpu::CommandEncoder,
    sources: &[(&wgpu::Buffer, u64)],
) -> Result<Vec<Vec<u8>>> {
    let readbacks: Vec<wgpu::Buffer> = sources
        .iter()
        .map(|&(src, bytes)| {
            let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(src, 0, &readback, 0, bytes);
            readback
        })
        .collect();
    ctx.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    for readback in &readbacks {
        let tx = tx.clone();
        readback.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
    }
    drop(tx);
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu {
            reason: format!("waiting for the device: {e}"),
        })?;
    for _ in &readbacks {
        if !matches!(rx.recv(), Ok(Ok(()))) {
            return Err(Error::Gpu {
                reason: "reading the results back failed".into(),
            });
        }
    }
    readbacks
        .iter()
        .map(|readback| {
            let view = readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::Gpu {
                    reason: format!("mapping the results: {e}"),
                })?;
            let out = view.to_vec();
            drop(view);
            readback.unmap();
            Ok(out)
        })
        .collect()
}

//! The GPU backend: wgpu compute with the WGSL of `shaders/`, one file per stage with the
//! stem of its CPU twin (`backend::cpu`). Only Vulkan, Metal and DX12 are requested,
//! never GL: on this machine kind the GL backend silently returns wrong data for cube
//! readbacks (`../shared/research/toolchain.md`).
//!
//! Every decision that is not per texel (roughness per mip, the near/far split per
//! tile, the sparse set, the source pyramid) comes from the shared plan
//! (`bake::fast`); the kernels differ from the CPU's only in summation order (one
//! sequential sum per invocation instead of 8 lanes), so they agree to f32 rounding.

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
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = BACKENDS;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| Error::Gpu {
            reason: format!(
                "no adapter on the Vulkan, Metal or DX12 backends ({e}); on Linux install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers libvulkan1` for the software one"
            ),
        })?;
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
        _ => return None,
    };
    Some(format!("{common}\n{body}"))
}

/// Every stage with a shader.
pub const STAGES: [&str; 1] = ["specular"];

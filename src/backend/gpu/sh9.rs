//! SH9 on the GPU (`shaders/sh9.wgsl`; the CPU twin is `backend::cpu::sh9`): the per-row
//! sums on the device, in chunks of rows that fit one storage binding, then the same
//! f64 `combine` as the CPU.

use crate::backend::cpu::sh9::{combine, phi_integrals, RowSums};
use crate::backend::gpu::GpuContext;
use crate::texture::Equirect;
use crate::Result;
use wgpu::util::DeviceExt;

/// Keep in sync: `Params` in shaders/sh9.wgsl (16 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    /// Probe width.
    pub width: u32,
    /// Rows in this chunk.
    pub rows: u32,
    /// Padding.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
}

/// Keep in sync: `Phi` in shaders/sh9.wgsl (32 bytes): the six phi integrals, padded.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Phi {
    /// P_0..P_3.
    pub a: [f32; 4],
    /// P_4, P_5, padding.
    pub b: [f32; 4],
}

/// The exact SH9 coefficients, the O(w h) sums on the GPU.
///
/// # Errors
/// [`Error::Gpu`](crate::Error::Gpu) if the device fails or one row exceeds a binding.
pub fn sh9_exact(ctx: &GpuContext, probe: &Equirect) -> Result<[[f64; 3]; 9]> {
    let (w, h) = (probe.width, probe.height);
    let phi: Vec<Phi> = phi_integrals(w)
        .iter()
        .map(|p| Phi {
            a: [p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32],
            b: [p[4] as f32, p[5] as f32, 0.0, 0.0],
        })
        .collect();
    let row_bytes = u64::from(w) * 16;
    ctx.check_binding("one probe row", row_bytes)?;
    let limit = ctx.limits.max_storage_buffer_binding_size.min(64 << 20);
    let chunk_rows = (limit / row_bytes).clamp(1, u64::from(h)) as u32;
    let pipeline = super::pipeline(ctx, "sh9")?;
    let layout = pipeline.get_bind_group_layout(0);
    let phi_buf = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phi integrals"),
            contents: bytemuck::cast_slice(&phi),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let mut rows: Vec<RowSums> = Vec::with_capacity(h as usize);
    let mut y0 = 0;
    while y0 < h {
        let n = chunk_rows.min(h - y0);
        let texels: Vec<[f32; 4]> = probe.texels[(y0 * w) as usize..((y0 + n) * w) as usize]
            .iter()
            .map(|t| [t[0], t[1], t[2], 0.0])
            .collect();
        let probe_buf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("probe rows"),
                contents: bytemuck::cast_slice(&texels),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let params = Params {
            width: w,
            rows: n,
            pad0: 0,
            pad1: 0,
        };
        let ubuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sh9 params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let out_bytes = u64::from(n) * 18 * 4;
        let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("row sums"),
            size: out_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sh9"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: probe_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: phi_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sh9") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sh9"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(n, 1, 1);
        }
        let bytes = super::submit_and_read(ctx, encoder, &out, out_bytes)?;
        let sums: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
        for r in sums.chunks_exact(18) {
            rows.push(std::array::from_fn(|q| {
                std::array::from_fn(|c| f64::from(r[q * 3 + c]))
            }));
        }
        y0 += n;
    }
    Ok(combine(&rows, h))
}

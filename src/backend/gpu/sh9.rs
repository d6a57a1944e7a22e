//! SH9 on the GPU (`shaders/sh9.wgsl`; the CPU twin is `backend::cpu::sh9`): the per-row
//! sums on the device, in chunks of rows that fit one storage binding, then the same
//! f64 `combine` as the CPU.

use crate::backend::gpu::GpuContext;
use crate::math::sh::{combine, phi_integrals, RowSums};
use crate::texture::Equirect;
use crate::Result;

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
    let phi_buf = super::storage(ctx, "phi integrals", &phi);
    let mut rows: Vec<RowSums> = Vec::with_capacity(h as usize);
    let mut y0 = 0;
    while y0 < h {
        let n = chunk_rows.min(h - y0);
        let texels: Vec<[f32; 4]> = probe
            .texels_in((y0 * w) as usize..((y0 + n) * w) as usize)
            .map(|t| [t[0], t[1], t[2], 0.0])
            .collect();
        let probe_buf = super::storage(ctx, "probe rows", &texels);
        let params = Params {
            width: w,
            rows: n,
            pad0: 0,
            pad1: 0,
        };
        let ubuf = super::uniform(ctx, "sh9 params", &params);
        let out_bytes = u64::from(n) * 18 * 4;
        let out = super::output(ctx, "row sums", out_bytes);
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sh9") });
        super::dispatch(
            ctx,
            &mut encoder,
            &pipeline,
            &[
                ubuf.as_entire_binding(),
                probe_buf.as_entire_binding(),
                phi_buf.as_entire_binding(),
                out.as_entire_binding(),
            ],
            (n, 1, 1),
        );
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

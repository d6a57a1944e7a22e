//! The Charlie (sheen) prefilter on the GPU (`shaders/charlie.wgsl`; the CPU twin is
//! `backend::cpu::charlie`, the plan `plan::charlie`): the lobes read the resident
//! pyramid and sparse set (`GpuSources`) by their tile runs; mip 0's rest and ring
//! cells are uploaded for it; one dispatch per face, one invocation per texel.

use crate::backend::gpu::specular::GpuSources;
use crate::backend::gpu::GpuContext;
use crate::plan::charlie::{CharlieLevel, RingCell};
use crate::texture::Cubemap;
use crate::Result;

/// Keep in sync: `Params` in shaders/charlie.wgsl (32 bytes, checked against naga's
/// layout by the tests).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    /// Output face size.
    pub size: u32,
    /// The face of this dispatch.
    pub face: u32,
    /// Ring points (mip 0; 0 for the lobes, which read their runs).
    pub count: u32,
    /// Texels of the sparse set (mips >= 1) or ring cells (mip 0).
    pub sun_count: u32,
    /// 1 / (2 alpha).
    pub half_k: f32,
    /// 1 on mip 0's ring.
    pub ring: u32,
    /// Face size of the ring's rest.
    pub top_size: u32,
    /// Output tiles per face side (mips >= 1).
    pub tiles_per_side: u32,
}

/// One Charlie mip (`backend::cpu::charlie::prefilter_charlie` on the GPU): mips >= 1
/// from the plan's pyramid level and the sparse set, mip 0 from `rest` and `cells`.
///
/// # Errors
/// [`crate::Error::Gpu`] if the device fails or a limit is exceeded.
pub fn prefilter_charlie(
    ctx: &GpuContext,
    sources: &GpuSources,
    pyramid_sizes: &[u32],
    top: &Cubemap,
    cells: &[RingCell],
    level: &CharlieLevel,
) -> Result<Cubemap> {
    let ring = level.is_ring();
    // Bindings may not be empty.
    let (tiles, run_list) = if ring {
        (vec![[0u32; 2]], vec![[0u32; 2]])
    } else {
        let r = level.tile_runs(pyramid_sizes);
        let runs = if r.runs.is_empty() {
            vec![[0u32; 2]]
        } else {
            r.runs
        };
        (r.tiles, runs)
    };
    // The ring reads only `top` and the cells, the lobes only the resident pyramid and
    // sparse set: the unused bindings get one texel.
    let top_texels: Vec<[f32; 4]> = if ring {
        top.to_rgba()
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect()
    } else {
        vec![[0.0; 4]]
    };
    // 6 x vec4 per cell (shaders/charlie.wgsl, `cells`); bindings may not be empty.
    let mut cell_words: Vec<[f32; 4]> = if ring {
        cells
            .iter()
            .flat_map(|c| {
                let p = |k: usize| [c.planes[k][0], c.planes[k][1], c.planes[k][2], 0.0];
                [
                    [c.centre[0], c.centre[1], c.centre[2], c.reach_sin],
                    p(0),
                    p(1),
                    p(2),
                    p(3),
                    [c.radiance[0], c.radiance[1], c.radiance[2], 0.0],
                ]
            })
            .collect()
    } else {
        Vec::new()
    };
    if cell_words.is_empty() {
        cell_words.push([0.0; 4]);
    }
    ctx.check_binding(
        "the ring cells",
        std::mem::size_of_val(&cell_words[..]) as u64,
    )?;
    ctx.check_binding(
        "the level-0 cube",
        std::mem::size_of_val(&top_texels[..]) as u64,
    )?;
    let size = level.size;
    let face_bytes = u64::from(size) * u64::from(size) * 16;
    ctx.check_binding("one output face", face_bytes)?;
    let pipeline = super::pipeline(ctx, "charlie")?;
    let top_buf = super::storage(ctx, "charlie rest", &top_texels);
    let cell_buf = super::storage(ctx, "charlie ring cells", &cell_words);
    ctx.check_binding(
        "the Charlie tile runs",
        std::mem::size_of_val(&run_list[..]) as u64,
    )?;
    let tiles_buf = super::storage(ctx, "charlie tiles", &tiles);
    let runs_buf = super::storage(ctx, "charlie runs", &run_list);
    let out = super::output(ctx, "charlie faces", 6 * face_bytes);
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("charlie"),
        });
    let mut keep = Vec::new();
    for face in 0..6u32 {
        let params = Params {
            size,
            face,
            count: level.ring_points,
            sun_count: if ring {
                cells.len() as u32
            } else {
                sources.sun_count
            },
            half_k: level.half_k as f32,
            ring: u32::from(ring),
            top_size: top.size,
            tiles_per_side: crate::plan::fast::tiles_per_side(size),
        };
        let ubuf = super::uniform(ctx, "charlie params", &params);
        let face_out = wgpu::BufferBinding {
            buffer: &out,
            offset: u64::from(face) * face_bytes,
            size: std::num::NonZeroU64::new(face_bytes),
        };
        super::dispatch(
            ctx,
            &mut encoder,
            &pipeline,
            &[
                ubuf.as_entire_binding(),
                sources.all.as_entire_binding(),
                sources.sun.as_entire_binding(),
                top_buf.as_entire_binding(),
                wgpu::BindingResource::Buffer(face_out),
                cell_buf.as_entire_binding(),
                tiles_buf.as_entire_binding(),
                runs_buf.as_entire_binding(),
            ],
            ((size * size).div_ceil(64), 1, 1),
        );
        keep.push(ubuf);
    }
    let bytes = super::submit_and_read(ctx, encoder, &out, 6 * face_bytes)?;
    drop(keep);
    let values: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    Ok(Cubemap {
        size,
        texels: values.iter().map(|v| [v[0], v[1], v[2]]).collect(),
    })
}

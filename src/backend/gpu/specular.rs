//! The fast specular prefilter and irradiance on the GPU (`shaders/specular.wgsl`; the
//! CPU twin is `backend::cpu::specular`). The source pyramid and the sparse set are
//! uploaded once and stay resident while every mip and the irradiance are computed;
//! only the finished faces are read back.

use crate::backend::gpu::GpuContext;
use crate::plan::fast::{tiles_per_side, KernelCut};
use crate::plan::source::{SourcePyramid, SourceSet};
use crate::plan::sparse::SparseTree;
use crate::texture::Cubemap;
use crate::Result;

/// Keep in sync: `Params` in shaders/specular.wgsl (32 bytes, checked against naga's
/// layout by the tests).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    /// alpha^2 (1 for the irradiance).
    pub a2: f32,
    /// (1 - alpha^2) / 2 (0 for the irradiance).
    pub c: f32,
    /// Output face size.
    pub size: u32,
    /// Output tiles per face side.
    pub tiles_per_side: u32,
    /// 1 / the kernel's integral over the sphere (`KernelCut::sparse_norm`).
    pub sparse_norm: f32,
    /// Padding (was the sparse set's count: its runs are per tile now).
    pub pad1: u32,
    /// The face of this dispatch.
    pub face: u32,
    /// Padding.
    pub pad: u32,
}

/// Keep in sync: `Texel` in shaders/specular.wgsl (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuTexel {
    /// Unit direction, solid angle (sr).
    pub dir_omega: [f32; 4],
    /// Radiance x solid angle, RGB; w unused.
    pub weighted: [f32; 4],
}

fn texels(set: &SourceSet) -> Vec<GpuTexel> {
    let mut v: Vec<GpuTexel> = (0..set.len())
        .map(|k| GpuTexel {
            dir_omega: [set.dir[0][k], set.dir[1][k], set.dir[2][k], set.omega[k]],
            weighted: [
                set.weighted[0][k],
                set.weighted[1][k],
                set.weighted[2][k],
                set.spread.get(k).copied().unwrap_or(0.0),
            ],
        })
        .collect();
    // Bindings may not be empty.
    if v.is_empty() {
        v.push(bytemuck::Zeroable::zeroed());
    }
    v
}

/// The resident inputs of the specular and irradiance stages.
pub struct GpuSources {
    /// `SourcePyramid::all`: every level, concatenated largest first.
    pub(super) all: wgpu::Buffer,
    /// The sparse set (what the Charlie kernels read whole).
    pub(super) sun: wgpu::Buffer,
    /// Its texel count.
    pub(super) sun_count: u32,
    /// The sparse tree's set (`plan::sparse::SparseTree::set`: texels and aggregates).
    pub(super) sparse: wgpu::Buffer,
    pipeline: wgpu::ComputePipeline,
}

impl GpuSources {
    /// Uploads the pyramid and the sparse set, and builds the pipeline.
    ///
    /// # Errors
    /// [`Error::Gpu`](crate::Error::Gpu) if a buffer exceeds the adapter's limits or the shader fails.
    pub fn new(
        ctx: &GpuContext,
        pyramid: &SourcePyramid,
        sun: &SourceSet,
        sparse: &SparseTree,
    ) -> Result<Self> {
        let data = texels(pyramid.all());
        ctx.check_binding(
            "the source pyramid",
            std::mem::size_of_val(&data[..]) as u64,
        )?;
        let all = super::storage(ctx, "source pyramid", &data);
        let sun_data = texels(sun);
        ctx.check_binding(
            "the sparse set",
            std::mem::size_of_val(&sun_data[..]) as u64,
        )?;
        let sun_buf = super::storage(ctx, "sparse set", &sun_data);
        let tree_data = texels(&sparse.set);
        ctx.check_binding(
            "the sparse tree",
            std::mem::size_of_val(&tree_data[..]) as u64,
        )?;
        let tree_buf = super::storage(ctx, "sparse tree", &tree_data);
        let pipeline = super::pipeline(ctx, "specular")?;
        Ok(GpuSources {
            all,
            sun: sun_buf,
            sun_count: sun.len() as u32,
            sparse: tree_buf,
            pipeline,
        })
    }
}

/// One dispatch set: every face of the cube of `cut`, each tile summed over its runs of
/// the pyramid and of the sparse tree (`backend::cpu::specular::sum_cut` on the GPU).
///
/// # Errors
/// [`Error::Gpu`](crate::Error::Gpu) if the device fails or a limit is exceeded.
pub fn sum_cut(ctx: &GpuContext, src: &GpuSources, cut: &KernelCut) -> Result<Cubemap> {
    let (size, a2, c) = (cut.size, cut.a2, cut.c);
    let tps = tiles_per_side(size);
    // One tile table and one run list for both: the pyramid's tiles first, then the
    // sparse tree's (at 6 tps^2 + tile), their runs after the pyramid's.
    let shift = cut.pyramid.runs.len() as u32;
    let mut tiles = cut.pyramid.tiles.clone();
    tiles.extend(
        cut.sparse
            .tiles
            .iter()
            .map(|&[a, b]| [a + shift, b + shift]),
    );
    let mut runs = cut.pyramid.runs.clone();
    runs.extend_from_slice(&cut.sparse.runs);
    // Bindings may not be empty.
    if runs.is_empty() {
        runs.push([0, 0]);
    }
    let face_bytes = u64::from(size) * u64::from(size) * 16;
    ctx.check_binding("one output face", face_bytes)?;
    let tiles_buf = super::storage(ctx, "tile runs", &tiles);
    let runs_buf = super::storage(ctx, "runs", &runs);
    let out = super::output(ctx, "faces", 6 * face_bytes);
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("specular"),
        });
    let mut keep = Vec::new();
    for face in 0..6u32 {
        let params = Params {
            a2,
            c,
            size,
            tiles_per_side: tps,
            sparse_norm: cut.sparse_norm,
            pad1: 0,
            face,
            pad: 0,
        };
        let ubuf = super::uniform(ctx, "params", &params);
        let face_out = wgpu::BufferBinding {
            buffer: &out,
            offset: u64::from(face) * face_bytes,
            size: std::num::NonZeroU64::new(face_bytes),
        };
        super::dispatch(
            ctx,
            &mut encoder,
            &src.pipeline,
            &[
                ubuf.as_entire_binding(),
                src.all.as_entire_binding(),
                src.sparse.as_entire_binding(),
                tiles_buf.as_entire_binding(),
                runs_buf.as_entire_binding(),
                wgpu::BindingResource::Buffer(face_out),
            ],
            (tps, tps, 1),
        );
        keep.push(ubuf);
    }
    let bytes = super::submit_and_read(ctx, encoder, &out, 6 * face_bytes)?;
    drop(keep);
    let values: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    let cube = Cubemap {
        size,
        texels: values.iter().map(|v| [v[0], v[1], v[2]]).collect(),
    };
    Ok(cube)
}

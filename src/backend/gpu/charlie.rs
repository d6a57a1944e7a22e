//! The Charlie (sheen) prefilter on the GPU (`shaders/charlie.wgsl`; the CPU twin is
//! `backend::cpu::charlie`, the plan `plan::charlie`): the lobes read the resident
//! pyramid and sparse set (`GpuSources`) by their tile runs; mip 0's rest and ring
//! cells are uploaded for it; one dispatch per face, one invocation per texel.

use crate::backend::gpu::specular::GpuSources;
use crate::backend::gpu::GpuContext;
use crate::plan::charlie::{ring_cell_runs, CharlieLevel, CharliePart, RingCell, RingWalk};
use crate::plan::fast::TileRuns;
use crate::plan::source::SourcePyramid;
use crate::plan::sparse::SparseTree;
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
    /// Mip 0's texel list mode: the length of the list of texels in `tile_runs` (`face`
    /// is then this dispatch's offset into it); 0 for a face. Mips >= 1: 1 where the runs
    /// are of the sparse set (`src` is then the sparse tree's set, the sum a numerator
    /// over the kernel's exact normalisation), else 0.
    pub count: u32,
    /// Texels of the sparse set (mips >= 1) or ring cells (mip 0).
    pub sun_count: u32,
    /// 1 / (2 alpha).
    pub half_k: f32,
    /// 1 on mip 0's ring.
    pub ring: u32,
    /// Face size of the ring's rest (`plan::charlie::ring_rest`); 0 for the cells alone.
    pub top_size: u32,
    /// Output tiles per face side: of the lobes' tile runs (mips >= 1; 0 for the sparse
    /// set's part alone, `CharliePart::Sun`: no runs, the kernel's exact normalisation),
    /// or of the ring cells' runs per tile (mip 0, `plan::charlie::ring_cell_runs`).
    pub tiles_per_side: u32,
}

/// The resources of one Charlie pass that differ between the lobes and the ring.
struct Pass<'a> {
    /// The ring's rest, `plan::charlie::ring_rest` (one dummy texel for the lobes).
    top: &'a [[f32; 4]],
    /// The ring cells, 6 x vec4 each (one dummy for the lobes).
    cells: Vec<[f32; 4]>,
    /// The lobes' or the ring cells' tile runs, or the ring's texel list.
    tiles: Vec<[u32; 2]>,
    /// Their runs (one dummy where there are none).
    runs: Vec<[u32; 2]>,
    /// What the runs index: the pyramid, or the sparse tree's set.
    src: &'a wgpu::Buffer,
    /// Per dispatch its params and output texels.
    dispatches: Vec<(Params, u32)>,
    sources: &'a GpuSources,
}

/// Runs `pass` and returns every dispatch's output texels, concatenated.
fn run(ctx: &GpuContext, pass: Pass<'_>) -> Result<Vec<[f32; 4]>> {
    ctx.check_binding(
        "the ring cells",
        std::mem::size_of_val(&pass.cells[..]) as u64,
    )?;
    ctx.check_binding("the ring's rest", std::mem::size_of_val(pass.top) as u64)?;
    ctx.check_binding(
        "the Charlie tile runs",
        std::mem::size_of_val(&pass.runs[..]) as u64,
    )?;
    ctx.check_binding(
        "the Charlie tiles",
        std::mem::size_of_val(&pass.tiles[..]) as u64,
    )?;
    let total: u64 = pass.dispatches.iter().map(|d| u64::from(d.1)).sum();
    let out_bytes = total.max(1) * 16;
    ctx.check_binding("the Charlie output", out_bytes)?;
    let pipeline = super::pipeline(ctx, "charlie")?;
    let top_buf = super::storage(ctx, "charlie rest", pass.top);
    let cell_buf = super::storage(ctx, "charlie ring cells", &pass.cells);
    let tiles_buf = super::storage(ctx, "charlie tiles", &pass.tiles);
    let runs_buf = super::storage(ctx, "charlie runs", &pass.runs);
    let out = super::output(ctx, "charlie out", out_bytes);
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("charlie"),
        });
    let mut keep = Vec::new();
    let mut offset = 0u64;
    for (params, texels) in &pass.dispatches {
        if *texels == 0 {
            continue;
        }
        let ubuf = super::uniform(ctx, "charlie params", params);
        let bytes = u64::from(*texels) * 16;
        let slice = wgpu::BufferBinding {
            buffer: &out,
            offset,
            size: std::num::NonZeroU64::new(bytes),
        };
        super::dispatch(
            ctx,
            &mut encoder,
            &pipeline,
            &[
                ubuf.as_entire_binding(),
                pass.src.as_entire_binding(),
                pass.sources.sun.as_entire_binding(),
                top_buf.as_entire_binding(),
                wgpu::BindingResource::Buffer(slice),
                cell_buf.as_entire_binding(),
                tiles_buf.as_entire_binding(),
                runs_buf.as_entire_binding(),
            ],
            (texels.div_ceil(64), 1, 1),
        );
        keep.push(ubuf);
        offset += bytes;
    }
    let bytes = super::submit_and_read(ctx, encoder, &out, out_bytes)?;
    drop(keep);
    let mut values: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    values.truncate(total as usize);
    Ok(values)
}

/// One Charlie mip (`backend::cpu::charlie::prefilter_charlie` on the GPU): mips >= 1
/// from the plan's pyramid level and the sparse set, mip 0 from `walk` and `cells`;
/// `part` of it (`CharlieLevel::passes`).
///
/// # Errors
/// [`crate::Error::Gpu`] if the device fails or a limit is exceeded.
#[allow(
    clippy::too_many_arguments,
    reason = "the CPU twin's inputs, and the device's context and resident sources"
)]
pub fn prefilter_charlie(
    ctx: &GpuContext,
    sources: &GpuSources,
    pyramid: &SourcePyramid,
    tree: &SparseTree,
    walk: Option<&RingWalk>,
    cells: &[RingCell],
    level: &CharlieLevel,
    part: CharliePart,
) -> Result<Cubemap> {
    let ring = level.is_ring();
    let sun_only = part == CharliePart::Sun;
    let cells = if ring && part != CharliePart::Rest {
        cells
    } else {
        &[][..]
    };
    // Bindings may not be empty; what a pass does not read gets one dummy element.
    let nonempty = |r: TileRuns| {
        let tiles = if r.tiles.is_empty() {
            vec![[0u32; 2]]
        } else {
            r.tiles
        };
        let runs = if r.runs.is_empty() {
            vec![[0u32; 2]]
        } else {
            r.runs
        };
        (tiles, runs)
    };
    let (tiles, runs) = nonempty(if ring {
        if cells.is_empty() {
            TileRuns::default()
        } else {
            ring_cell_runs(cells, level.size)
        }
    } else if sun_only {
        level.sun_runs(tree, pyramid.floor_luminance())
    } else {
        level.tile_runs(pyramid.sizes())
    });
    let walk = walk.filter(|_| ring && !sun_only);
    let top: &[[f32; 4]] = walk.map_or(&[[0.0; 4]], |w| &w.table);
    // 6 x vec4 per cell (shaders/charlie.wgsl, `cells`).
    let mut cell_words: Vec<[f32; 4]> = cells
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
        .collect();
    if cell_words.is_empty() {
        cell_words.push([0.0; 4]);
    }
    let size = level.size;
    ctx.check_binding("one output face", u64::from(size) * u64::from(size) * 16)?;
    let dispatches = (0..6u32)
        .map(|face| {
            let params = Params {
                size,
                face,
                count: u32::from(!ring && sun_only),
                sun_count: match (ring, part) {
                    (true, _) => cells.len() as u32,
                    (false, CharliePart::Whole) => sources.sun_count,
                    (false, _) => 0,
                },
                half_k: level.half_k as f32,
                ring: u32::from(ring),
                top_size: walk.map_or(0, |w| w.size),
                tiles_per_side: if ring && cells.is_empty() {
                    0
                } else {
                    crate::plan::fast::tiles_per_side(size)
                },
            };
            (params, size * size)
        })
        .collect();
    let values = run(
        ctx,
        Pass {
            top,
            cells: cell_words,
            tiles,
            runs,
            src: if !ring && sun_only {
                &sources.sparse
            } else {
                &sources.all
            },
            dispatches,
            sources,
        },
    )?;
    Ok(Cubemap {
        size,
        texels: values.iter().map(|v| [v[0], v[1], v[2]]).collect(),
    })
}

/// Invocations per list dispatch (64 per workgroup, under the 65535 workgroups of one
/// dispatch dimension).
const LIST_CHUNK: u32 = 64 * 65_535;

/// Mip 0's rest ring (no cells) at the full size of `level` for the texels `list`
/// (`backend::cpu::charlie::ring_list` on the GPU).
///
/// # Errors
/// [`crate::Error::Gpu`] if the device fails or a limit is exceeded.
pub fn ring_list(
    ctx: &GpuContext,
    sources: &GpuSources,
    walk: &RingWalk,
    level: &CharlieLevel,
    list: &[u32],
) -> Result<Vec<[f32; 3]>> {
    let len = list.len() as u32;
    let dispatches = (0..len.div_ceil(LIST_CHUNK))
        .map(|c| {
            let params = Params {
                size: level.size,
                face: c * LIST_CHUNK,
                count: len,
                sun_count: 0,
                half_k: 0.0,
                ring: 1,
                top_size: walk.size,
                tiles_per_side: 0,
            };
            (params, (len - c * LIST_CHUNK).min(LIST_CHUNK))
        })
        .collect();
    let mut tiles: Vec<[u32; 2]> = list.iter().map(|&k| [k, 0]).collect();
    if tiles.is_empty() {
        tiles.push([0, 0]);
    }
    let values = run(
        ctx,
        Pass {
            top: &walk.table,
            cells: vec![[0.0; 4]],
            tiles,
            runs: vec![[0u32; 2]],
            src: &sources.all,
            dispatches,
            sources,
        },
    )?;
    Ok(values.iter().map(|v| [v[0], v[1], v[2]]).collect())
}

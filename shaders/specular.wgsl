// The fast specular prefilter and the irradiance sum (src/backend/cpu/specular.rs):
// per output texel r, sum over source texels l of K(r, l) * (radiance * dw) and
// K(r, l) * dw, with K = max(mu, 0) / (a2 + c q)^2, q = 1 - mu = |r - l|^2 / 2.
// GGX: a2 = alpha^2, c = (1 - a2) / 2 (the NDF up to a constant that cancels);
// irradiance: a2 = 1, c = 0 (the clamped cosine). Each tile sums its runs of the
// concatenated source pyramid (its quadtree cut, plan::fast::FastLevel::tile_runs), and
// its runs of the sparse bright tree (texels near the lobe, cell aggregates far from it,
// plan::sparse::SparseTree::tile_runs), normalised by the kernel's exact integral. One workgroup
// per output tile.

// Keep in sync: backend::gpu::specular::Params (#[repr(C)], 32 bytes).
struct Params {
    a2: f32,
    c: f32,
    size: u32,
    tiles_per_side: u32,
    // 1 / the kernel's integral over the sphere: the sparse set's normaliser (its texels
    // are summed exactly; the pyramid's weights normalise the pyramid alone).
    sparse_norm: f32,
    pad1: u32,
    // The face this dispatch computes (one dispatch per face keeps each output binding
    // at size^2 texels, within lavapipe's 128 MiB per binding up to 2048 faces).
    face: u32,
    pad: u32,
}

// Keep in sync: backend::gpu::specular::GpuTexel (#[repr(C)], 32 bytes).
struct Texel {
    // Unit direction and solid angle (sr).
    dir_omega: vec4<f32>,
    // Radiance x solid angle, RGB; w: the sparse texel's spread m2 (0: a point).
    weighted: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
// Every level of the source pyramid, concatenated largest first.
@group(0) @binding(1) var<storage, read> src: array<Texel>;
// The sparse tree's texels and cell aggregates.
@group(0) @binding(2) var<storage, read> sun: array<Texel>;
// Per tile (face, row, column order): its range [start, end) of runs of `src`; then, at
// 6 tiles_per_side^2 + tile, its range of runs of `sun`.
@group(0) @binding(3) var<storage, read> tile_runs: array<vec2<u32>>;
// Runs [start, end) of texels (of `src`, then of `sun`).
@group(0) @binding(4) var<storage, read> runs: array<vec2<u32>>;
// The face's texels, row-major.
@group(0) @binding(5) var<storage, read_write> out_texels: array<vec4<f32>>;

struct Acc {
    num: vec3<f32>,
    den: f32,
}

fn kernel_weight(r: vec3<f32>, l: vec3<f32>) -> f32 {
    let d = r - l;
    let q = 0.5 * dot(d, d);
    let t = params.a2 + params.c * q;
    return max(1.0 - q, 0.0) / (t * t);
}

fn add_texel(acc: ptr<function, Acc>, r: vec3<f32>, t: Texel) {
    let k = kernel_weight(r, t.dir_omega.xyz);
    (*acc).den += k * t.dir_omega.w;
    (*acc).num += k * t.weighted.xyz;
}

// kernel_weight of a sparse texel of spread m2 = t.weighted.w, its clamp taken as the
// texel's mean (plan::source::horizon_ramp, with 1 - mu^2 = q (2 - q)).
fn add_sparse(acc: ptr<function, Acc>, r: vec3<f32>, t: Texel) {
    let d = r - t.dir_omega.xyz;
    let q = 0.5 * dot(d, d);
    let tt = params.a2 + params.c * q;
    let mu = 1.0 - q;
    let e2 = 1.5 * t.weighted.w * q * (2.0 - q);
    var ramp = max(mu, 0.0);
    if (mu * mu < e2) {
        let e = sqrt(e2);
        let p = mu + e;
        ramp = p * p / (4.0 * e);
    }
    let k = ramp / (tt * tt);
    (*acc).den += k * t.dir_omega.w;
    (*acc).num += k * t.weighted.xyz;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let n = params.size;
    let t = min(TILE, n);
    if (lid.x >= t || lid.y >= t) {
        return;
    }
    let face = params.face;
    let ti = wg.x;
    let tj = wg.y;
    let tile = (face * params.tiles_per_side + tj) * params.tiles_per_side + ti;
    let i = ti * t + lid.x;
    let j = tj * t + lid.y;
    let r = texel_direction(face, i, j, n);
    var acc = Acc(vec3<f32>(0.0), 0.0);
    let tr = tile_runs[tile];
    for (var k = tr.x; k < tr.y; k++) {
        let run = runs[k];
        for (var s = run.x; s < run.y; s++) {
            add_texel(&acc, r, src[s]);
        }
    }
    var extra = Acc(vec3<f32>(0.0), 0.0);
    let sr = tile_runs[6u * params.tiles_per_side * params.tiles_per_side + tile];
    for (var k = sr.x; k < sr.y; k++) {
        let run = runs[k];
        for (var s = run.x; s < run.y; s++) {
            add_sparse(&extra, r, sun[s]);
        }
    }
    var value = extra.num * params.sparse_norm;
    if (acc.den > 0.0) {
        value += acc.num / acc.den;
    }
    out_texels[j * n + i] = vec4<f32>(value, 1.0);
}

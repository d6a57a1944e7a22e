// The Charlie (sheen) prefilter (src/backend/cpu/charlie.rs; plan and definition in
// src/plan/charlie.rs). Mips >= 1: per output texel r, sum over the plan's pyramid
// level of K(mu) (radiance x dw) / sum K(mu) dw, K(mu) = max(mu, 0) (1 - mu)^half_k,
// mu = r.l, the sparse bright set added to the numerator (or, with tiles_per_side =
// 0, the sparse set alone over the kernel's exact normalisation). Mip 0 (ring = 1): the mean
// of level 0 along the great circle perpendicular to r (the frame of the Sample
// Renderer's generateTBN): the rest (level 0 without the sparse set) at points,
// nearest texel (none: count = 0), plus each ring cell's sparse radiance times the
// circle's exact angle inside it / 2 pi (ring_arc). One invocation per output texel,
// one dispatch per face.

// Keep in sync: backend::gpu::charlie::Params (#[repr(C)], 32 bytes).
struct Params {
    size: u32,
    face: u32,
    // Ring points (mip 0).
    count: u32,
    // Texels of the sparse set (mips >= 1) or ring cells (mip 0).
    sun_count: u32,
    half_k: f32,
    // 1 on mip 0's ring.
    ring: u32,
    // Face size of the ring's rest.
    top_size: u32,
    // Output tiles per face side (mips >= 1, plan::fast::tiles_per_side); 0 for the
    // sparse set's part alone (plan::charlie::CharliePart::Sun).
    tiles_per_side: u32,
}

// Keep in sync: backend::gpu::specular::GpuTexel (#[repr(C)], 32 bytes).
struct Texel {
    dir_omega: vec4<f32>,
    weighted: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
// The pyramid's concatenated texels (mips >= 1).
@group(0) @binding(1) var<storage, read> src: array<Texel>;
@group(0) @binding(2) var<storage, read> sun: array<Texel>;
// The rest (the probe without the sparse set at the chain's top face), face-major,
// row-major, RGB + 1 (mip 0).
@group(0) @binding(3) var<storage, read> top: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> out_face: array<vec4<f32>>;
// Mip 0's ring cells (plan::charlie::RingCell), 6 per cell: (centre, reach_sin), the
// four half-space normals (p, 0), (sparse radiance, 0).
@group(0) @binding(5) var<storage, read> cells: array<vec4<f32>>;
// Mips >= 1: per output tile (face, row, column order) its range [start, end) of runs,
// and the runs [start, end) of `src` (plan::charlie::CharlieLevel::tile_runs). Mip 0
// with tiles_per_side > 0: tile_runs holds a list of texels (x) instead.
@group(0) @binding(6) var<storage, read> tile_runs: array<vec2<u32>>;
@group(0) @binding(7) var<storage, read> runs: array<vec2<u32>>;
// (TILE: plan::fast::TILE, from the shared prelude.)
// Keep in sync: plan::charlie::RING_RESEED.
const RING_RESEED: u32 = 32u;

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

// x mod 2 pi in [0, 2 pi) (Rust's rem_euclid).
fn wrap(x: f32) -> f32 {
    let r = x - TAU * floor(x / TAU);
    return select(r, 0.0, r >= TAU);
}

// backend::cpu::charlie::ring_arc: the angle of the circle {t cos a + b sin a} inside
// ring cell k, where its four half circles overlap.
fn ring_arc(t: vec3<f32>, b: vec3<f32>, k: u32) -> f32 {
    let p0 = cells[6u * k + 1u].xyz;
    var start = atan2(dot(p0, b), dot(p0, t)) - 0.5 * PI;
    var len = PI;
    for (var q = 2u; q < 5u; q = q + 1u) {
        let p = cells[6u * k + q].xyz;
        let h = atan2(dot(p, b), dot(p, t)) - 0.5 * PI;
        let delta = wrap(h - start);
        if (delta < len) {
            start = h;
            len = min(len - delta, PI);
        } else {
            len = min(len, delta + PI - TAU);
        }
        if (len <= 0.0) {
            return 0.0;
        }
    }
    return len;
}

fn to_index(c: f32, ma: f32, n: u32) -> u32 {
    let x = floor((c / ma + 1.0) * 0.5 * f32(n));
    return min(u32(max(x, 0.0)), n - 1u);
}

// Index of the texel of a face-major, row-major cube of face size n that d falls in
// (Vulkan face selection, as math::direction::direction_to_cube).
fn lookup_index(d: vec3<f32>, n: u32) -> u32 {
    let a = abs(d);
    var face = 0u;
    var sc = 0.0;
    var tc = 0.0;
    var ma = 0.0;
    if (a.x >= a.y && a.x >= a.z) {
        ma = a.x;
        tc = -d.y;
        if (d.x >= 0.0) { face = 0u; sc = -d.z; } else { face = 1u; sc = d.z; }
    } else if (a.y >= a.z) {
        ma = a.y;
        sc = d.x;
        if (d.y >= 0.0) { face = 2u; tc = d.z; } else { face = 3u; tc = -d.z; }
    } else {
        ma = a.z;
        tc = -d.y;
        if (d.z >= 0.0) { face = 4u; sc = d.x; } else { face = 5u; sc = -d.x; }
    }
    return (face * n + to_index(tc, ma, n)) * n + to_index(sc, ma, n);
}

fn kernel(mu: f32) -> f32 {
    if (mu <= 0.0) {
        return 0.0;
    }
    return mu * pow(max(1.0 - mu, 0.0), params.half_k);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = params.size;
    // Mip 0's texel list (tiles_per_side: its length; face: this dispatch's offset):
    // texel tile_runs[face + gid.x].x of the cube; otherwise texel gid.x of `face`.
    var r = vec3<f32>(0.0);
    if (params.ring == 1u && params.tiles_per_side > 0u) {
        let q = params.face + gid.x;
        if (q >= params.tiles_per_side) {
            return;
        }
        let k = tile_runs[q].x;
        r = texel_direction(k / (n * n), k % n, (k / n) % n, n);
    } else {
        if (gid.x >= n * n) {
            return;
        }
        r = texel_direction(params.face, gid.x % n, gid.x / n, n);
    }
    if (params.ring == 1u) {
        var up = vec3<f32>(0.0, 1.0, 0.0);
        if (abs(r.y) > 0.999) {
            up = vec3<f32>(0.0, 0.0, sign(r.y));
        }
        let t = normalize(cross(up, r));
        let b = cross(r, t);
        let step = 6.28318530717959 / f32(max(params.count, 1u));
        // backend::cpu::charlie::ring_texel: rotated point to point, re-seeded every
        // RING_RESEED (plan::charlie) points.
        let ss = sin(step);
        let cs = cos(step);
        var s = 0.0;
        var c = 1.0;
        var acc = vec3<f32>(0.0);
        for (var k = 0u; k < params.count; k = k + 1u) {
            if (k % RING_RESEED == 0u) {
                let phi = step * (f32(k) + 0.5);
                s = sin(phi);
                c = cos(phi);
            }
            let d = t * c + b * s;
            let s1 = s * cs + c * ss;
            c = c * cs - s * ss;
            s = s1;
            acc = acc + top[lookup_index(d, params.top_size)].xyz;
        }
        var ring = acc / f32(max(params.count, 1u));
        for (var k = 0u; k < params.sun_count; k = k + 1u) {
            let c = cells[6u * k];
            if (abs(dot(r, c.xyz)) > c.w) {
                continue;
            }
            ring = ring + (ring_arc(t, b, k) / TAU) * cells[6u * k + 5u].xyz;
        }
        out_face[gid.x] = vec4<f32>(ring, 1.0);
        return;
    }
    var num = vec3<f32>(0.0);
    var den = 0.0;
    if (params.tiles_per_side == 0u) {
        // plan::charlie::kernel_norm: 2 pi / ((h + 1)(h + 2)).
        den = TAU / ((params.half_k + 1.0) * (params.half_k + 2.0));
    } else {
        let t = min(TILE, n);
        let tile = (params.face * params.tiles_per_side + (gid.x / n) / t)
            * params.tiles_per_side + (gid.x % n) / t;
        let tr = tile_runs[tile];
        for (var q = tr.x; q < tr.y; q = q + 1u) {
            let run = runs[q];
            for (var k = run.x; k < run.y; k = k + 1u) {
                let s = src[k];
                let w = kernel(dot(r, s.dir_omega.xyz));
                den = den + w * s.dir_omega.w;
                num = num + w * s.weighted.xyz;
            }
        }
    }
    for (var k = 0u; k < params.sun_count; k = k + 1u) {
        let s = sun[k];
        num = num + kernel(dot(r, s.dir_omega.xyz)) * s.weighted.xyz;
    }
    out_face[gid.x] = vec4<f32>(num / den, 1.0);
}

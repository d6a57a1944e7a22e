// The Charlie (sheen) prefilter (src/backend/cpu/charlie.rs; plan and definition in
// src/plan/charlie.rs). Mips >= 1: per output texel r, sum over the plan's pyramid
// level of K(mu) (radiance x dw) / sum K(mu) dw, K(mu) = max(mu, 0) (1 - mu)^half_k,
// mu = r.l, the sparse bright set added to the numerator. Mip 0 (ring = 1): the mean
// of the specular level 0 along the great circle perpendicular to r (the frame of the
// Sample Renderer's generateTBN), nearest texel. One invocation per output texel, one
// dispatch per face.

// Keep in sync: backend::gpu::charlie::Params (#[repr(C)], 32 bytes).
struct Params {
    size: u32,
    face: u32,
    // Texels of the summed level (mips >= 1) or ring points (mip 0).
    count: u32,
    sun_count: u32,
    half_k: f32,
    // 1 on mip 0's ring.
    ring: u32,
    // Face size of the ring's source (the specular level 0).
    top_size: u32,
    pad: u32,
}

// Keep in sync: backend::gpu::specular::GpuTexel (#[repr(C)], 32 bytes).
struct Texel {
    dir_omega: vec4<f32>,
    weighted: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
// The summed pyramid level (mips >= 1).
@group(0) @binding(1) var<storage, read> src: array<Texel>;
@group(0) @binding(2) var<storage, read> sun: array<Texel>;
// The specular level 0, face-major, row-major, RGB + 1 (mip 0).
@group(0) @binding(3) var<storage, read> top: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> out_face: array<vec4<f32>>;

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
    if (gid.x >= n * n) {
        return;
    }
    let r = texel_direction(params.face, gid.x % n, gid.x / n, n);
    if (params.ring == 1u) {
        var up = vec3<f32>(0.0, 1.0, 0.0);
        if (abs(r.y) > 0.999) {
            up = vec3<f32>(0.0, 0.0, sign(r.y));
        }
        let t = normalize(cross(up, r));
        let b = cross(r, t);
        let step = 6.28318530717959 / f32(params.count);
        var acc = vec3<f32>(0.0);
        for (var k = 0u; k < params.count; k = k + 1u) {
            let phi = step * (f32(k) + 0.5);
            let d = t * cos(phi) + b * sin(phi);
            acc = acc + top[lookup_index(d, params.top_size)].xyz;
        }
        out_face[gid.x] = vec4<f32>(acc / f32(params.count), 1.0);
        return;
    }
    var num = vec3<f32>(0.0);
    var den = 0.0;
    for (var k = 0u; k < params.count; k = k + 1u) {
        let s = src[k];
        let w = kernel(dot(r, s.dir_omega.xyz));
        den = den + w * s.dir_omega.w;
        num = num + w * s.weighted.xyz;
    }
    for (var k = 0u; k < params.sun_count; k = k + 1u) {
        let s = sun[k];
        num = num + kernel(dot(r, s.dir_omega.xyz)) * s.weighted.xyz;
    }
    out_face[gid.x] = vec4<f32>(num / den, 1.0);
}

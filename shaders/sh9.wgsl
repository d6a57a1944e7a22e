// SH9's O(w h) part (src/backend/cpu/sh9.rs): per probe row y, the sums
// S[y][q][c] = sum_x L(x, y)[c] P_q(x) of the radiance against the six phi integrals of
// each column. One workgroup per row; each invocation sums a fixed stride of columns,
// then a fixed-order tree reduction, so the result never depends on scheduling.

// Keep in sync: backend::gpu::sh9::Params (#[repr(C)], 16 bytes).
struct Params {
    width: u32,
    rows: u32,
    pad0: u32,
    pad1: u32,
}

// Keep in sync: backend::gpu::sh9::Phi (#[repr(C)], 32 bytes): P_0..P_3, P_4, P_5.
struct Phi {
    a: vec4<f32>,
    b: vec4<f32>,
}

const LANES: u32 = 64u;

@group(0) @binding(0) var<uniform> params: Params;
// The chunk's rows of radiance, RGB (w unused).
@group(0) @binding(1) var<storage, read> probe: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> phi: array<Phi>;
// Per row of the chunk: 18 sums, [q * 3 + channel].
@group(0) @binding(3) var<storage, read_write> sums: array<f32>;

var<workgroup> partial: array<array<f32, 18>, 64>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let row = wg.x;
    var acc: array<f32, 18>;
    for (var k = 0u; k < 18u; k++) {
        acc[k] = 0.0;
    }
    if (row < params.rows) {
        for (var x = lid; x < params.width; x += LANES) {
            let l = probe[row * params.width + x].xyz;
            let p = phi[x];
            let q = array<f32, 6>(p.a.x, p.a.y, p.a.z, p.a.w, p.b.x, p.b.y);
            for (var i = 0u; i < 6u; i++) {
                acc[i * 3u] += l.x * q[i];
                acc[i * 3u + 1u] += l.y * q[i];
                acc[i * 3u + 2u] += l.z * q[i];
            }
        }
    }
    partial[lid] = acc;
    workgroupBarrier();
    for (var stride = LANES / 2u; stride > 0u; stride /= 2u) {
        if (lid < stride) {
            for (var k = 0u; k < 18u; k++) {
                partial[lid][k] += partial[lid + stride][k];
            }
        }
        workgroupBarrier();
    }
    if (lid == 0u && row < params.rows) {
        for (var k = 0u; k < 18u; k++) {
            sums[row * 18u + k] = partial[0][k];
        }
    }
}

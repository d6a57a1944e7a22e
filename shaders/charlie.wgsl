// The Charlie (sheen) prefilter (src/backend/cpu/charlie.rs; plan and definition in
// src/plan/charlie.rs). Mips >= 1: per output texel r, sum over the plan's pyramid
// level of K(mu) (radiance x dw) / sum K(mu) dw, K(mu) = max(mu, 0) (1 - mu)^half_k,
// mu = r.l, the sparse bright set added to the numerator (or, with tiles_per_side =
// 0, the sparse set alone over the kernel's exact normalisation). Mip 0 (ring = 1): the mean
// of level 0 along the great circle perpendicular to r: the rest (level 0 without the
// sparse set) walked face by face along the circle's line (ring_rest; none: top_size =
// 0), plus each ring cell of the texel's tile its sparse radiance times the circle's
// exact angle inside it / 2 pi
// (ring_arc). One invocation per output texel, one dispatch per face.

// Keep in sync: backend::gpu::charlie::Params (#[repr(C)], 32 bytes).
struct Params {
    size: u32,
    face: u32,
    // Mip 0: the length of the texel list in tile_runs (list mode), or 0. Mips >= 1: 1
    // where the runs are of the sparse tree's set (src), else 0.
    count: u32,
    // Texels of the sparse set (mips >= 1) or ring cells (mip 0).
    sun_count: u32,
    half_k: f32,
    // 1 on mip 0's ring.
    ring: u32,
    // Face size of the ring's rest (0: the cells alone).
    top_size: u32,
    // Output tiles per face side (plan::fast::tiles_per_side) of the lobes' runs (mips
    // >= 1; 0 for the sparse set's part alone, plan::charlie::CharliePart::Sun) or of
    // the ring cells' runs (mip 0).
    tiles_per_side: u32,
}

// Keep in sync: backend::gpu::specular::GpuTexel (#[repr(C)], 32 bytes).
struct Texel {
    dir_omega: vec4<f32>,
    weighted: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
// The pyramid's concatenated texels (mips >= 1), or the sparse tree's set (count = 1).
@group(0) @binding(1) var<storage, read> src: array<Texel>;
@group(0) @binding(2) var<storage, read> sun: array<Texel>;
// The rest (the probe without the sparse set at the chain's top face), face-major,
// row-major, as plan::charlie::ring_rest weights it, (RGB w, w), and sums it along each
// row: per face the rows' differences of their n + 1 prefix sums, the last row's prefix
// sums, the rows' totals; then transposed (mip 0).
@group(0) @binding(3) var<storage, read> top: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> out_face: array<vec4<f32>>;
// Mip 0's ring cells (plan::charlie::RingCell), 6 per cell: (centre, reach_sin), the
// four half-space normals (p, 0), (sparse radiance, 0).
@group(0) @binding(5) var<storage, read> cells: array<vec4<f32>>;
// Mips >= 1: per output tile (face, row, column order) its range [start, end) of runs,
// and the runs [start, end) of `src` (plan::charlie::CharlieLevel::tile_runs). Mip 0:
// the same of ring cells (plan::charlie::ring_cell_runs), or in list mode (count > 0)
// a list of texels (x).
@group(0) @binding(6) var<storage, read> tile_runs: array<vec2<u32>>;
@group(0) @binding(7) var<storage, read> runs: array<vec2<u32>>;
// (TILE: plan::fast::TILE, from the shared prelude.)

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

// backend::cpu::charlie::ring_arc: the angle of the circle perpendicular to r inside
// ring cell k (m = r . centre), from the four half-spaces' bounds on tan of the angle
// from the centre's projection.
fn ring_arc(r: vec3<f32>, m: f32, k: u32) -> f32 {
    let c = cells[6u * k].xyz;
    let w = cross(r, c);
    var lo = -3.0e38;
    var hi = 3.0e38;
    for (var q = 1u; q < 5u; q = q + 1u) {
        let p = cells[6u * k + q].xyz;
        let a = dot(p, c) - m * dot(p, r);
        let b = dot(p, w);
        if (b > 0.0) {
            lo = max(lo, -a / b);
        } else if (b < 0.0) {
            hi = min(hi, -a / b);
        } else if (a < 0.0) {
            return 0.0;
        }
    }
    if (hi <= lo) {
        return 0.0;
    }
    return atan2(hi - lo, 1.0 + hi * lo);
}

// plan::charlie::face_line: the circle perpendicular to r on `face` as the line
// ro + a ru + b rv = 0 of the face coordinates.
fn face_line(face: u32, r: vec3<f32>) -> vec3<f32> {
    switch face {
        case 0u: { return vec3<f32>(r.x, -r.z, -r.y); }
        case 1u: { return vec3<f32>(-r.x, r.z, -r.y); }
        case 2u: { return vec3<f32>(r.y, r.x, r.z); }
        case 3u: { return vec3<f32>(-r.y, r.x, -r.z); }
        case 4u: { return vec3<f32>(r.z, r.x, -r.y); }
        default: { return vec3<f32>(-r.z, -r.x, -r.y); }
    }
}

// The row (0..n - 1) at row coordinate y.
fn row_of(y: f32, n: u32) -> i32 {
    return clamp(i32(y), 0, i32(n) - 1);
}

// Row j of the rest's table at `base` (plan::charlie::ring_rest: n + 2 rows of n + 1)
// at x in [0, n], linearly interpolated.
fn table_at(base: u32, j: u32, x: f32) -> vec4<f32> {
    let n = params.top_size;
    let i = clamp(i32(x), 0, i32(n) - 1);
    let at = base + j * (n + 1u) + u32(i);
    let lo = top[at];
    return lo + (top[at + 1u] - lo) * (x - f32(i));
}

// Row j's antiderivative at an end x of the line (backend::cpu::charlie::ring_rest): 0 at
// x = 0, the row's total at x = n, else row 0's prefix sums or row n - 1's (table row n).
fn line_end(base: u32, j: i32, x: f32) -> vec4<f32> {
    let n = params.top_size;
    if (x <= 0.0) {
        return vec4<f32>(0.0);
    }
    if (x >= f32(n)) {
        return top[base + (n + 1u) * (n + 1u) + u32(j)];
    }
    if (j == 0) {
        return table_at(base, 0u, x);
    }
    return table_at(base, n, x);
}

// backend::cpu::charlie::ring_rest: the rest's mean along the circle perpendicular to r,
// each face's line taken along the axis it is at most 45 deg to, row by row, one read
// per row crossed (the rows' difference there) and the antiderivative at the two ends.
fn ring_rest(r: vec3<f32>) -> vec3<f32> {
    let n = params.top_size;
    let nf = f32(n);
    let block = (n + 2u) * (n + 1u);
    var acc = vec4<f32>(0.0);
    for (var face = 0u; face < 6u; face = face + 1u) {
        let l = face_line(face, r);
        let ro = l.x;
        var p = l.y;
        var q = l.z;
        var base = face * block;
        if (abs(l.z) < abs(l.y)) {
            // The transposed copy (plan::charlie::ring_rest) for the walk along b.
            p = l.z;
            q = l.y;
            base = (6u + face) * block;
        }
        if (abs(ro) > 2.0 * abs(q)) {
            continue;
        }
        let m = -p / q;
        let y0 = 0.5 * nf * (1.0 - (ro - p) / q);
        var xs = 0.0;
        var xe = nf;
        if (m != 0.0) {
            let a = -y0 / m;
            let b = (nf - y0) / m;
            xs = max(xs, min(a, b));
            xe = min(xe, max(a, b));
        } else if (y0 < 0.0 || y0 > nf) {
            continue;
        }
        if (xs >= xe) {
            continue;
        }
        // Row by row: each crossing adds -/+ the rows' difference there (the two rows'
        // antiderivatives telescoped), the ends the antiderivative itself.
        let js = row_of(y0 + m * xs, n);
        let je = row_of(y0 + m * xe, n);
        var f = line_end(base, je, xe) - line_end(base, js, xs);
        if (js != je) {
            var step = -1;
            var edge = 0;
            if (je > js) {
                step = 1;
                edge = 1;
            }
            let inv_m = 1.0 / m;
            var j = js;
            var xa = xs;
            var crossed = vec4<f32>(0.0);
            loop {
                if (j == je) {
                    break;
                }
                let xb = clamp((f32(j + edge) - y0) * inv_m, xa, xe);
                crossed = crossed + table_at(base, u32(j + edge), xb);
                j = j + step;
                xa = xb;
            }
            f = f - crossed * f32(step);
        }
        acc = acc + (1.0 / abs(q)) * f;
    }
    return acc.xyz / acc.w;
}

// The output tile (face, row, column order) of this face's texel x (row-major, face n).
fn tile_of(x: u32, n: u32) -> u32 {
    let t = min(TILE, n);
    return (params.face * params.tiles_per_side + (x / n) / t) * params.tiles_per_side
        + (x % n) / t;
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
    if (params.ring == 1u && params.count > 0u) {
        let q = params.face + gid.x;
        if (q >= params.count) {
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
        var ring = vec3<f32>(0.0);
        if (params.top_size > 0u) {
            ring = ring_rest(r);
        }
        if (params.sun_count > 0u) {
            let tr = tile_runs[tile_of(gid.x, n)];
            for (var q = tr.x; q < tr.y; q = q + 1u) {
                let run = runs[q];
                for (var k = run.x; k < run.y; k = k + 1u) {
                    let c = cells[6u * k];
                    let m = dot(r, c.xyz);
                    if (abs(m) > c.w) {
                        continue;
                    }
                    ring = ring + (ring_arc(r, m, k) / TAU) * cells[6u * k + 5u].xyz;
                }
            }
        }
        out_face[gid.x] = vec4<f32>(ring, 1.0);
        return;
    }
    var num = vec3<f32>(0.0);
    var den = 0.0;
    // The sparse set's part alone (count = 1: the runs are of the sparse tree's set,
    // texels and cluster aggregates, plan::charlie::CharlieLevel::sun_runs) over the
    // kernel's exact normalisation, plan::charlie::kernel_norm: 2 pi / ((h + 1)(h + 2)).
    let sun_alone = params.count == 1u;
    if (sun_alone) {
        den = TAU / ((params.half_k + 1.0) * (params.half_k + 2.0));
    }
    if (params.tiles_per_side > 0u) {
        let tr = tile_runs[tile_of(gid.x, n)];
        for (var q = tr.x; q < tr.y; q = q + 1u) {
            let run = runs[q];
            for (var k = run.x; k < run.y; k = k + 1u) {
                let s = src[k];
                let w = kernel(dot(r, s.dir_omega.xyz));
                if (!sun_alone) {
                    den = den + w * s.dir_omega.w;
                }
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

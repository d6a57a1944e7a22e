// The split-sum LUT (src/backend/cpu/brdf_lut.rs, derivation in src/bake/lut.rs) in f32:
// the same two segments split at the horizon cut, the same lattice pairs from the
// shared plan, with three reformulations for f32:
// - 1 - xi is carried exactly (from 1 - t of the plan and 1 - xi1 of the closed-form
//   CDF), so the GGX inverse CDF keeps its precision when alpha^2 ~ 1e-10;
// - D is written in sin^2 (not (1 - c)(1 + c)), and acos as atan2 (lavapipe's acos is
//   off by 1.6e-4);
// - the sums are blocked three levels deep (16 pairs, 16 blocks, the rest), since ~8000
//   terms summed in one f32 would lose up to 5e-4; blocked, the worst case is ~3e-6 and
//   no compiler reassociation can undo it (it could undo a compensated sum).
// One invocation per texel; x = NdotV, y = perceptual roughness, texel centres.

// Keep in sync: backend::gpu::brdf_lut::Params (#[repr(C)], 32 bytes).
struct Params {
    width: u32,
    height: u32,
    // bake::lut::LutVariant as backend::gpu::brdf_lut::variant_code numbers it.
    variant: u32,
    pair_count: u32,
    // 1 / N, N the lattice size.
    inv_n: f32,
    // The first row of this dispatch.
    row0: u32,
    rows: u32,
    pad: u32,
}

// Keep in sync: backend::gpu::brdf_lut::Pair (#[repr(C)], 32 bytes).
struct Pair {
    t: f32,
    one_minus_t: f32,
    dt: f32,
    pad: f32,
    y: vec2<f32>,
    cos_pi_y: vec2<f32>,
}

const PI: f32 = 3.14159265358979;
const SCHLICK: u32 = 0u;
const SCHLICK_ANALYTIC: u32 = 1u;
const SMITH: u32 = 2u;
const SMITH_CORRELATED: u32 = 3u;
const MULTISCATTER: u32 = 4u;
const CHARLIE: u32 = 5u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pairs: array<Pair>;
@group(0) @binding(2) var<storage, read_write> out_texels: array<vec2<f32>>;

fn safe_acos(x: f32) -> f32 {
    return atan2(sqrt(max((1.0 - x) * (1.0 + x), 0.0)), x);
}

fn g1_smith(n_dot_x: f32, a2: f32) -> f32 {
    return 2.0 * n_dot_x / (n_dot_x + sqrt(a2 + (1.0 - a2) * n_dot_x * n_dot_x));
}

fn g1_schlick(n_dot_x: f32, k: f32) -> f32 {
    return n_dot_x / (n_dot_x * (1.0 - k) + k);
}

fn g2_smith_correlated(n_dot_l: f32, n_dot_v: f32, a2: f32) -> f32 {
    let lv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let vl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 2.0 * n_dot_l * n_dot_v / (lv + vl);
}

fn fresnel_weight(v_dot_h: f32) -> f32 {
    let m = clamp(1.0 - v_dot_h, 0.0, 1.0);
    let m2 = m * m;
    return m2 * m2 * m;
}

// The integrand over p(h) for a half-vector at polar (sin_h, n_dot_h), azimuth cos.
fn term(n_dot_v: f32, sin_v: f32, alpha: f32, r: f32, sin_h: f32, n_dot_h: f32, cos_phi: f32) -> vec2<f32> {
    let v_dot_h = sin_v * sin_h * cos_phi + n_dot_v * n_dot_h;
    let n_dot_l = 2.0 * v_dot_h * n_dot_h - n_dot_v;
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
        return vec2<f32>(0.0);
    }
    let a2 = alpha * alpha;
    var g = 0.0;
    switch params.variant {
        case SCHLICK: { g = g1_schlick(n_dot_l, alpha / 2.0) * g1_schlick(n_dot_v, alpha / 2.0); }
        case SCHLICK_ANALYTIC: {
            let k = (r + 1.0) * (r + 1.0) / 8.0;
            g = g1_schlick(n_dot_l, k) * g1_schlick(n_dot_v, k);
        }
        case SMITH: { g = g1_smith(n_dot_l, a2) * g1_smith(n_dot_v, a2); }
        case CHARLIE: {
            let v = 1.0 / (4.0 * (n_dot_l + n_dot_v - n_dot_l * n_dot_v));
            return vec2<f32>(4.0 * v * n_dot_l * v_dot_h / n_dot_h, 0.0);
        }
        default: { g = g2_smith_correlated(n_dot_l, n_dot_v, a2); }
    }
    let w = g * v_dot_h / (n_dot_h * n_dot_v);
    let fc = fresnel_weight(v_dot_h);
    if (params.variant == MULTISCATTER) {
        return vec2<f32>(fc * w, w);
    }
    return vec2<f32>((1.0 - fc) * w, fc * w);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    let jj = gid.y;
    if (i >= params.width || jj >= params.rows) {
        return;
    }
    let j = params.row0 + jj;
    let n_dot_v = clamp((f32(i) + 0.5) / f32(params.width), 1e-6, 1.0 - 1e-6);
    let r = clamp((f32(j) + 0.5) / f32(params.height), 1e-5, 1.0);
    let alpha = r * r;
    let a2 = alpha * alpha;
    let charlie = params.variant == CHARLIE;
    let sin_v = sqrt((1.0 - n_dot_v) * (1.0 + n_dot_v));
    let theta_v = atan2(sin_v, n_dot_v);
    let theta1 = PI / 4.0 - 0.5 * theta_v;
    let theta2 = PI / 4.0 + 0.5 * theta_v;
    let s1 = sin(theta1);
    let c1 = cos(theta1);
    var xi1 = 0.0;
    var one_minus_xi1 = 1.0;
    if (charlie) {
        xi1 = pow(s1, 2.0 + 1.0 / alpha);
        one_minus_xi1 = 1.0 - xi1;
    } else {
        let d = s1 * s1 + a2 * c1 * c1;
        xi1 = s1 * s1 / d;
        one_minus_xi1 = a2 * c1 * c1 / d;
    }
    let cot_v = n_dot_v / sin_v;
    let ln_t1 = log(theta1);
    let ln_t2 = log(theta2);
    let ln_d1 = log(PI / 2.0 - theta1);
    let ln_d2 = log(PI / 2.0 - theta2);
    var total = vec2<f32>(0.0);
    var mid = vec2<f32>(0.0);
    var block = vec2<f32>(0.0);
    for (var k = 0u; k < params.pair_count; k++) {
        if (k % 16u == 0u && k > 0u) {
            mid += block;
            block = vec2<f32>(0.0);
            if (k % 256u == 0u) {
                total += mid;
                mid = vec2<f32>(0.0);
            }
        }
        let p = pairs[k];
        // Segment 1: theta in [0, theta1], every azimuth.
        var s = 0.0;
        var c = 1.0;
        if (charlie) {
            // sin = (xi1 t)^e with a tiny e at small alpha: 1 - sin from expm1's series,
            // or cos would come from 1 - sin in f32 and lose everything.
            let z = alpha / (1.0 + 2.0 * alpha) * log(xi1 * p.t);
            s = exp(z);
            var one_minus_s = 1.0 - s;
            if (abs(z) < 0.01) {
                one_minus_s = -z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
            }
            c = sqrt(max(one_minus_s * (1.0 + s), 0.0));
        } else {
            let xi = xi1 * p.t;
            let omx = one_minus_xi1 + xi1 * p.one_minus_t;
            let t2 = a2 * xi / omx;
            c = 1.0 / sqrt(1.0 + t2);
            s = sqrt(t2) * c;
        }
        let w1 = xi1 * p.dt;
        block += w1 * (term(n_dot_v, sin_v, alpha, r, s, c, p.cos_pi_y.x)
            + term(n_dot_v, sin_v, alpha, r, s, c, p.cos_pi_y.y));
        // Segment 2: theta in [theta1, theta2], azimuth up to the horizon cut.
        var jac = 0.0;
        if (charlie) {
            let delta = exp(ln_d2 + (ln_d1 - ln_d2) * p.t);
            c = sin(delta);
            s = cos(delta);
            // s^(1/alpha) with 1/alpha up to 1e5: ln(s) = ln(1 - x), x = 1 - cos(delta)
            // = 2 sin^2(delta / 2) exactly, by its series where x is small (f32 log(s)
            // near s = 1 would cost 1e-4 relative after the exponent).
            let hx = sin(0.5 * delta);
            let x = 2.0 * hx * hx;
            var ln_s = log(s);
            if (x < 0.01) {
                ln_s = -x * (1.0 + x * (0.5 + x * (1.0 / 3.0 + x * 0.25)));
            }
            var dch = 0.0;
            if (s > 0.0) {
                dch = (2.0 + 1.0 / alpha) * exp(ln_s / alpha) / (2.0 * PI);
            }
            jac = 2.0 * PI * dch * c * s * delta * (ln_d1 - ln_d2);
        } else {
            let theta = exp(ln_t1 + (ln_t2 - ln_t1) * p.t);
            s = sin(theta);
            c = cos(theta);
            let den = s * s + a2 * c * c;
            let d = a2 / (PI * den * den);
            jac = 2.0 * PI * d * c * s * theta * (ln_t2 - ln_t1);
        }
        let cos_phi_max = clamp(-cot_v * (c * c - s * s) / (2.0 * s * c), -1.0, 1.0);
        let phi_max = safe_acos(cos_phi_max);
        let w2 = jac * p.dt * phi_max / PI;
        block += w2 * (term(n_dot_v, sin_v, alpha, r, s, c, cos(phi_max * p.y.x))
            + term(n_dot_v, sin_v, alpha, r, s, c, cos(phi_max * p.y.y)));
    }
    total += mid + block;
    out_texels[jj * params.width + i] = total * params.inv_n;
}

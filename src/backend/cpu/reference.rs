//! The brute-force reference (`--quality reference`): f64, every source texel, the
//! contract's integrals with the probe constant over each of its texels. Slow but
//! exact up to the stated sub-sampling; the measure every fast path is tested against.
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernels and the formulas"
)]

use crate::backend::cpu::cube_from_directions;
use crate::math::brdf::d_ggx;
use crate::math::direction::equirect_direction;
use crate::math::sh::{sh9_basis, IRRADIANCE_BAND_FACTOR};
use crate::math::solid_angle::equirect_texel_solid_angle;
use crate::plan::specular::SpecularLevel;
use crate::texture::{Cubemap, Equirect};
use glam::DVec3;
use rayon::prelude::*;

/// A probe as weighted point samples: direction, radiance and solid angle of every
/// (sub-)texel centre.
struct Samples {
    dirs: Vec<DVec3>,
    radiance: Vec<[f64; 3]>,
    weight: Vec<f64>,
    /// Per sample its spread m2 (`math::cell::Cell::m2`); empty: points.
    spread: Vec<f64>,
}

/// Each probe texel split into `sub` x `sub` parts, each its own sample.
fn probe_samples(probe: &Equirect, sub: u32) -> Samples {
    let (w, h) = (probe.width, probe.height);
    let (ws, hs) = (w * sub, h * sub);
    let mut s = Samples {
        dirs: vec![],
        radiance: vec![],
        weight: vec![],
        spread: vec![],
    };
    for y in 0..hs {
        let dw = equirect_texel_solid_angle(y, ws, hs);
        for x in 0..ws {
            let t = probe.texel(((y / sub) * w + x / sub) as usize);
            s.dirs.push(equirect_direction(
                (f64::from(x) + 0.5) / f64::from(ws),
                (f64::from(y) + 0.5) / f64::from(hs),
            ));
            s.radiance.push(t.map(f64::from));
            s.weight.push(dw);
        }
    }
    s
}

pub use crate::backend::cpu::resample::{area_resample, area_resample_masked};

/// The midpoint rule's tolerance, per texel of its own contribution, for the texels
/// brighter than [`BRIGHT_RATIO`] times the mean (`math::cell::midpoint_bound`) ...
pub const BRIGHT_TOLERANCE: f64 = 1e-4;
/// ... and for the rest: over a region of one radiance the numerator's and the
/// denominator's errors are the same fraction and cancel, so only the radiance's
/// variation across a lobe carries it.
pub const DIM_TOLERANCE: f64 = 1e-3;
/// Texels brighter than this many times the probe's mean luminance are bright.
pub const BRIGHT_RATIO: f64 = 4.0;

/// A probe as samples for lobes of GGX `alpha`: each texel split into s x s parts of
/// exact solid angle, each at its centroid with its spread (for the horizon's kink,
/// `plan::source::horizon_ramp`), with s the fewest (at most 16) that holds the
/// midpoint bound to [`BRIGHT_TOLERANCE`] or [`DIM_TOLERANCE`]. A part's centroid
/// is at its own phi centre, so the splits and the parts' rows are taken per row.
fn specular_samples(probe: &Equirect, alpha: f64) -> Samples {
    use crate::math::cell::{
        equirect_cell, equirect_part_rows, equirect_parts, ggx_curvature, split_for, PartRow,
    };
    use crate::texture::equirect::LUMINANCE;
    let (w, h) = (probe.width, probe.height);
    let k = ggx_curvature(alpha);
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let mean = crate::plan::source::mean_luminance(probe);
    // Per row, per class (dim, bright): its split's part rows.
    let rows: Vec<[Vec<PartRow>; 2]> = (0..h)
        .into_par_iter()
        .map(|y| {
            [DIM_TOLERANCE, BRIGHT_TOLERANCE].map(|tol| {
                let s = split_for(tol, 16, &k, |s, a, b| equirect_cell(0, y, w, h, s, a, b));
                equirect_part_rows(y, w, h, s)
            })
        })
        .collect();
    let mut out = Samples {
        dirs: vec![],
        radiance: vec![],
        weight: vec![],
        spread: vec![],
    };
    for y in 0..h {
        for x in 0..w {
            let t = probe.texel((y * w + x) as usize);
            let class = usize::from(lum(t) > BRIGHT_RATIO * mean);
            for (dir, omega, m2) in equirect_parts(x, w, &rows[y as usize][class]) {
                out.dirs.push(dir);
                out.radiance.push(t.map(f64::from));
                out.weight.push(omega);
                out.spread.push(m2);
            }
        }
    }
    out
}

/// Levels >= 1: P(R) = Integral L D(h) max(R.l, 0) dl / Integral D(h) max(R.l, 0) dl with
/// n = v = R, summed over every probe texel. Probe texels are split where the lobe is
/// narrow against them, by the midpoint rule's bound (`specular_samples`).
#[must_use]
pub fn specular(probe: &Equirect, level: &SpecularLevel) -> Cubemap {
    let kernel = specular_kernel(probe, level);
    cube_from_directions(level.size, kernel)
}

/// [`specular`] at the given directions only (unit), in parallel.
#[must_use]
pub fn specular_at(probe: &Equirect, level: &SpecularLevel, dirs: &[DVec3]) -> Vec<[f64; 3]> {
    let kernel = specular_kernel(probe, level);
    dirs.par_iter().map(|&d| kernel(d)).collect()
}

fn specular_kernel(probe: &Equirect, level: &SpecularLevel) -> impl Fn(DVec3) -> [f64; 3] + Sync {
    let s = specular_samples(probe, level.alpha);
    let alpha = level.alpha;
    move |r: DVec3| {
        let mut num = [0.0f64; 3];
        let mut den = 0.0;
        for k in 0..s.dirs.len() {
            let l = s.dirs[k];
            let r_dot_l = r.dot(l);
            // The clamp as the part's mean over its spread (`plan::source::horizon_ramp`).
            let e2 = 1.5 * s.spread[k] * (1.0 - r_dot_l * r_dot_l);
            let ramp = if r_dot_l * r_dot_l < e2 {
                let e = e2.sqrt();
                (r_dot_l + e).powi(2) / (4.0 * e)
            } else {
                r_dot_l.max(0.0)
            };
            if ramp <= 0.0 {
                continue;
            }
            let h = (l + r).normalize();
            let w = d_ggx(r.dot(h), alpha) * ramp * s.weight[k];
            den += w;
            for c in 0..3 {
                num[c] += s.radiance[k][c] * w;
            }
        }
        if den > 0.0 {
            num.map(|v| v / den)
        } else {
            [0.0; 3]
        }
    }
}

/// Irradiance I(n) = (1/pi) Integral L max(n.l, 0) dl over every probe texel (2 x 2
/// sub-samples below 64 rows). The sum is normalised by its own weight, whose exact
/// value (1/pi) Integral max(n.l, 0) dl is 1: that removes the quadrature's error on the
/// horizon kink from the furnace (a constant probe gives exactly that constant) and
/// changes other probes by at most the same ~1e-5.
#[must_use]
pub fn irradiance(probe: &Equirect, size: u32) -> Cubemap {
    cube_from_directions(size, irradiance_kernel(probe))
}

/// [`irradiance`] at the given directions only (unit), in parallel.
#[must_use]
pub fn irradiance_at(probe: &Equirect, dirs: &[DVec3]) -> Vec<[f64; 3]> {
    let kernel = irradiance_kernel(probe);
    dirs.par_iter().map(|&d| kernel(d)).collect()
}

fn irradiance_kernel(probe: &Equirect) -> impl Fn(DVec3) -> [f64; 3] + Sync {
    let sub = if probe.height < 64 { 2 } else { 1 };
    let s = probe_samples(probe, sub);
    move |n: DVec3| {
        let mut acc = [0.0f64; 3];
        let mut total = 0.0;
        for k in 0..s.dirs.len() {
            let w = n.dot(s.dirs[k]).max(0.0) * s.weight[k];
            total += w;
            for c in 0..3 {
                acc[c] += s.radiance[k][c] * w;
            }
        }
        acc.map(|v| v / total)
    }
}

/// The contract's SH9 irradiance coefficients of the piecewise-constant probe, exact
/// (`backend::cpu::sh9`). Also used by the fast path (it is cheap).
#[must_use]
pub fn sh9_exact(probe: &Equirect) -> [[f64; 3]; 9] {
    crate::backend::cpu::sh9::sh9_exact(probe)
}

/// SH9 by texel-centre quadrature (for tests of [`sh9_exact`]).
#[must_use]
pub fn sh9_midpoint(probe: &Equirect, sub: u32) -> [[f64; 3]; 9] {
    let s = probe_samples(probe, sub);
    let mut coeffs = [[0.0f64; 3]; 9];
    for k in 0..s.dirs.len() {
        let y = sh9_basis(s.dirs[k]);
        for b in 0..9 {
            for c in 0..3 {
                coeffs[b][c] += s.radiance[k][c] * y[b] * s.weight[k] * IRRADIANCE_BAND_FACTOR[b];
            }
        }
    }
    coeffs
}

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
use std::f64::consts::PI;

/// A probe as weighted point samples: direction, radiance and solid angle of every
/// (sub-)texel centre.
struct Samples {
    dirs: Vec<DVec3>,
    radiance: Vec<[f64; 3]>,
    weight: Vec<f64>,
}

/// Each probe texel split into `sub` x `sub` parts, each its own sample.
fn probe_samples(probe: &Equirect, sub: u32) -> Samples {
    let (w, h) = (probe.width, probe.height);
    let (ws, hs) = (w * sub, h * sub);
    let mut s = Samples {
        dirs: vec![],
        radiance: vec![],
        weight: vec![],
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

/// Levels >= 1: P(R) = Integral L D(h) max(R.l, 0) dl / Integral D(h) max(R.l, 0) dl with
/// n = v = R, summed over every probe texel. Probe texels are sub-sampled when the lobe
/// is narrow against them (sub = ceil(2 texel angle / alpha), at most 16).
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
    let texel_angle = PI / f64::from(probe.height);
    let sub = ((2.0 * texel_angle / level.alpha.max(1e-6)).ceil() as u32).clamp(1, 16);
    let s = probe_samples(probe, sub);
    let alpha = level.alpha;
    move |r: DVec3| {
        let mut num = [0.0f64; 3];
        let mut den = 0.0;
        for k in 0..s.dirs.len() {
            let l = s.dirs[k];
            let r_dot_l = r.dot(l);
            if r_dot_l <= 0.0 {
                continue;
            }
            let h = (l + r).normalize();
            let w = d_ggx(r.dot(h), alpha) * r_dot_l * s.weight[k];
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

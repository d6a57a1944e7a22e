//! Shading of the preview: glTF 2.0 metallic-roughness through the split sum, exactly
//! as docs/preview.md states it, with the bake's own prefiltered cube, irradiance and
//! LUT. Per pixel, with n the sphere's normal and v = +Z (towards the camera):
//!
//! ```text
//! R = 2 (n.v) n - v
//! F0 = mix(0.04 s, base, metallic),  F90 = mix(s, 1, metallic)   (s = specularFactor)
//! (A, B) = LUT(n.v, r)
//! specular = P(R, r) (F0 A + F90 B)        P sampled trilinearly at the bake's lod(r)
//! diffuse  = base (1 - metallic) I(n)
//! out      = sRGB_OETF(clamp(exposure (specular + diffuse), 0, 1))
//! ```

use super::load::{Bake, Diffuse, Lut};
use super::scene::{tone_map, Scene};
use crate::io::ktx2_read::KtxImage;
use crate::math::direction::direction_to_cube;
use crate::math::sh::sh9_eval;
use crate::plan::specular::RoughnessMapping;
use glam::DVec3;
use rayon::prelude::*;

/// The mip (fractional) that holds perceptual roughness `r` in `cube`, the inverse of
/// the bake's mapping (`plan::specular::RoughnessMapping::lod`).
#[must_use]
pub fn lod(mapping: RoughnessMapping, r: f64, cube: &KtxImage) -> f64 {
    mapping.lod(r.clamp(0.0, 1.0), cube.levels.len(), cube.width)
}

/// Bilinear sample of one face of mip `m` at direction `d`, clamped to the face's edge
/// texels (no filtering across faces: GPUs blend across the seam, which differs only
/// within half a texel of a face edge).
fn sample_level(cube: &KtxImage, m: usize, d: DVec3) -> [f64; 3] {
    let (face, a, b) = direction_to_cube(d);
    let (n, _) = cube.level_size(m);
    let data = &cube.levels[m];
    let n_f = f64::from(n);
    // Texel centres sit at (i + 0.5) / n in s = (a + 1) / 2 (contract, "Cube maps").
    let x = ((a + 1.0) * 0.5 * n_f - 0.5).clamp(0.0, n_f - 1.0);
    let y = ((b + 1.0) * 0.5 * n_f - 0.5).clamp(0.0, n_f - 1.0);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(n as usize - 1), (y0 + 1).min(n as usize - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let base = face.index() * (n as usize) * (n as usize);
    let at = |i: usize, j: usize| {
        let k = (base + j * n as usize + i) * 3;
        [0, 1, 2].map(|c| f64::from(data[k + c]))
    };
    let (p00, p10, p01, p11) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
    [0, 1, 2].map(|c| {
        let top = p00[c] + (p10[c] - p00[c]) * fx;
        let bottom = p01[c] + (p11[c] - p01[c]) * fx;
        top + (bottom - top) * fy
    })
}

/// Trilinear sample of a cube at fractional mip `lod`.
#[must_use]
pub fn sample_cube(cube: &KtxImage, d: DVec3, lod: f64) -> [f64; 3] {
    let last = cube.levels.len() - 1;
    let lod = lod.clamp(0.0, last as f64);
    let m0 = lod.floor() as usize;
    let m1 = (m0 + 1).min(last);
    let f = lod - m0 as f64;
    let (a, b) = (sample_level(cube, m0, d), sample_level(cube, m1, d));
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * f)
}

/// Bilinear LUT lookup at (NdotV, r), texel centres at (i + 0.5) / N (contract,
/// "Split-sum BRDF look-up table"), clamped to the edge texels.
#[must_use]
pub fn sample_lut(lut: &Lut, n_dot_v: f64, r: f64) -> [f64; 2] {
    let (w, h, t) = lut;
    let x = (n_dot_v * f64::from(*w) - 0.5).clamp(0.0, f64::from(*w - 1));
    let y = (r * f64::from(*h) - 0.5).clamp(0.0, f64::from(*h - 1));
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(*w as usize - 1), (y0 + 1).min(*h as usize - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let at = |i: usize, j: usize| t[j * *w as usize + i].map(f64::from);
    let (p00, p10, p01, p11) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
    [0, 1].map(|c| {
        let top = p00[c] + (p10[c] - p00[c]) * fx;
        let bottom = p01[c] + (p11[c] - p01[c]) * fx;
        top + (bottom - top) * fy
    })
}

/// I(n) from the bake's irradiance cube (bilinear, level 0) or its SH9.
#[must_use]
pub fn irradiance(diffuse: &Diffuse, n: DVec3) -> [f64; 3] {
    match diffuse {
        Diffuse::Cube(c) => sample_level(c, 0, n),
        Diffuse::Sh9(sh) => sh9_eval(sh, n),
    }
}

/// Linear radiance (before exposure) of every pixel, row 0 at the top; `None` where
/// the pixel sees the background.
#[must_use]
pub fn render_linear(bake: &Bake, scene: &Scene) -> Vec<Option<[f64; 3]>> {
    (0..scene.width * scene.height)
        .into_par_iter()
        .map(|k| {
            let (px, py) = (k % scene.width, k / scene.width);
            let (idx, n) = scene.hit(px, py)?;
            let s = &scene.spheres[idx];
            let n = DVec3::from(n);
            let v = DVec3::Z;
            let n_dot_v = n.dot(v).max(1e-4);
            let r_dir = 2.0 * n_dot_v * n - v;
            let pre = sample_cube(
                &bake.specular,
                r_dir,
                lod(bake.mapping, s.roughness, &bake.specular),
            );
            let [a, b] = sample_lut(&bake.lut, n_dot_v, s.roughness);
            let irr = irradiance(&bake.diffuse, n);
            let f90 = s.specular_factor + (1.0 - s.specular_factor) * s.metallic;
            Some([0, 1, 2].map(|c| {
                let f0 = 0.04 * s.specular_factor
                    + (s.base_color[c] - 0.04 * s.specular_factor) * s.metallic;
                pre[c] * (f0 * a + f90 * b) + s.base_color[c] * (1.0 - s.metallic) * irr[c]
            }))
        })
        .collect()
}

/// The tone-mapped render as 8-bit sRGB RGB, row-major, row 0 at the top.
#[must_use]
pub fn render(bake: &Bake, scene: &Scene) -> Vec<u8> {
    let bg = scene.background.map(|c| tone_map(c, 1.0));
    render_linear(bake, scene)
        .into_iter()
        .flat_map(|p| match p {
            Some(rgb) => rgb.map(|c| tone_map(c, scene.exposure)),
            None => bg,
        })
        .collect()
}

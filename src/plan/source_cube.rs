//! The cube probe's twin of `plan::source::split_sun`: the same rule (luminance above
//! `rule.ratio` times the probe's solid-angle-weighted mean, at most
//! `rule.max_texels`, brightest first, ties by index), over the source cube's
//! texels with their exact solid angles, each split as `rule.split` says into parts
//! sampled at their centroids.

use crate::math::cell::{cube_cell, Cell};
use crate::math::direction::CubeFace;
use crate::math::solid_angle::face_area_integral;
use crate::plan::source::{brightest, split_cap, BrightRule, SourceSet};
use crate::texture::equirect::LUMINANCE;
use crate::texture::CubeProbe;
use rayon::prelude::*;

/// The exact solid angles of one row `j` of a face of `n` (the same on every face).
fn row_solid_angles(j: u32, n: u32) -> Vec<f64> {
    let c = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let f0: Vec<f64> = (0..=n).map(|i| face_area_integral(c(i), c(j))).collect();
    let f1: Vec<f64> = (0..=n)
        .map(|i| face_area_integral(c(i), c(j + 1)))
        .collect();
    (0..n as usize)
        .map(|i| f1[i + 1] - f0[i + 1] - f1[i] + f0[i])
        .collect()
}

/// The bright texels of a cube probe: a mask over its face stack (for the source,
/// where they count as black) and the sparse set itself.
#[must_use]
pub fn split_sun_cube(probe: &CubeProbe, rule: &BrightRule) -> (Vec<bool>, SourceSet) {
    let n = probe.size();
    let nu = n as usize;
    let faces = probe.faces();
    let lum = |t: [f32; 3]| (0..3).map(|c| LUMINANCE[c] * f64::from(t[c])).sum::<f64>();
    let omegas: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|j| row_solid_angles(j, n))
        .collect();
    // Rows side by side, each summed in order, row sums added in row order.
    let rows: Vec<f64> = (0..6 * nu)
        .into_par_iter()
        .map(|row| {
            let o = &omegas[row % nu];
            let mut sum = 0.0;
            faces
                .texels_in(row * nu..(row + 1) * nu)
                .zip(o)
                .for_each(|(t, w)| sum += lum(t) * w);
            sum
        })
        .collect();
    let mean = rows.iter().sum::<f64>() / (4.0 * std::f64::consts::PI);
    let threshold = rule.ratio * mean;
    let bright: Vec<(f64, usize)> = (0..6 * nu)
        .into_par_iter()
        .flat_map_iter(|row| {
            let mut found = Vec::new();
            faces
                .texels_in(row * nu..(row + 1) * nu)
                .enumerate()
                .for_each(|(i, t)| {
                    let l = lum(t);
                    if l > threshold && l > 0.0 {
                        found.push((l, row * nu + i));
                    }
                });
            found
        })
        .collect();
    let bright = brightest(bright, rule);
    let texel = |k: usize| {
        let (face, j, i) = (k / (nu * nu), (k / nu) % nu, k % nu);
        let f = CubeFace::from_index(face).unwrap_or(CubeFace::PosX);
        (f, i as u32, j as u32)
    };
    // The split depends on the texel's place on its face alone.
    let splits: Vec<u32> = bright
        .par_iter()
        .map(|&k| {
            let (_, i, j) = texel(k);
            rule.split
                .split(|s, a, b| cube_cell(CubeFace::PosZ, i, j, n, s, a, b))
        })
        .collect();
    let cap = split_cap(&splits);
    let cells: Vec<Vec<Cell>> = bright
        .par_iter()
        .zip(&splits)
        .map(|(&k, &s)| {
            let (f, i, j) = texel(k);
            let s = s.min(cap);
            (0..s * s)
                .map(|p| cube_cell(f, i, j, n, s, p % s, p / s))
                .collect()
        })
        .collect();
    let mut mask = vec![false; faces.len()];
    let mut sun = SourceSet::default();
    for (&k, cells) in bright.iter().zip(&cells) {
        mask[k] = true;
        let radiance = faces.texel(k).map(f64::from);
        for c in cells {
            sun.push_cell(c.dir, radiance, c.omega, c.m2);
        }
    }
    (mask, sun)
}

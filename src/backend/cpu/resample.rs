//! Level 0 and the fast path's source: the box (area) resample of the probe over each
//! cube texel's footprint (`shaders/resample.wgsl` is the GPU twin). Derivation in
//! docs/architecture.md, "Level 0: the footprint polygon".
#![allow(
    clippy::needless_range_loop,
    reason = "per-channel loops mirror the WGSL kernel"
)]

use crate::math::direction::{direction_to_equirect_texel, CubeFace, EquirectLocator};
use crate::math::footprint::{chord_errors, exact_overlaps};
use crate::math::polygon::grid_overlaps;
use crate::math::solid_angle::face_area_integral;
use crate::plan::fast::AreaRule;
use crate::texture::equirect::{half_texel, rgbe_texel, ProbeTexels};
use crate::texture::{Cubemap, Equirect};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Level 0: the box (area) resample of the probe over each cube texel's footprint,
/// by [`AreaRule::DEFAULT`].
#[must_use]
pub fn area_resample(probe: &Equirect, size: u32) -> Cubemap {
    area_resample_masked(probe, size, None, AreaRule::DEFAULT).0
}

/// A cube texel's sums over its overlaps: with and without the sparse set, the total
/// solid angle, and the range of the overlapped texels' largest channel with their count
/// (the contrast the cheap rules' error bound is weighed against).
#[derive(Clone, Copy, Debug)]
struct Sums {
    full: [f64; 3],
    rest: [f64; 3],
    omega: f64,
    lo: f32,
    hi: f32,
    texels: u32,
    last: usize,
}

impl Default for Sums {
    fn default() -> Self {
        Sums {
            full: [0.0; 3],
            rest: [0.0; 3],
            omega: 0.0,
            lo: f32::MAX,
            hi: 0.0,
            texels: 0,
            last: usize::MAX,
        }
    }
}

/// The most chords per edge a texel is refined to before it is integrated exactly.
const MAX_CHORDS: u32 = 16;

/// |z| beyond which a texel is integrated by sub-cells (phi degenerates at the poles).
const POLAR_Z: f64 = 0.995;

/// The (phi, z) of a direction.
fn phi_z(d: glam::DVec3) -> (f64, f64) {
    (d.z.atan2(d.x), d.y / d.length())
}

/// The texel's footprint polygon, its points `raw` in (phi, z) (taken relative to the
/// first, phi unwrapped), intersected with the probe's texel grid: calls `add(probe texel index, solid angle)` per overlapped texel and returns the
/// probe columns and rows it spans, `[c0, c1, r0, r1]` (columns unwrapped). `None` (and
/// no call) where the polygon is not used.
fn polygon_overlaps<const M: usize>(
    probe: &Equirect,
    raw: &[(f64, f64)],
    row_cos: &[f64],
    mut add: impl FnMut(usize, f64),
) -> Option<[i64; 4]> {
    let (w, h) = (probe.width, probe.height);
    let mut pts = [(0.0f64, 0.0f64); M];
    let (phi0, z0) = raw[0];
    for (p, &(mut phi, z)) in pts.iter_mut().zip(raw) {
        if z.abs() > POLAR_Z {
            return None;
        }
        // Unwrap across phi = +-pi.
        if phi - phi0 > PI {
            phi -= 2.0 * PI;
        } else if phi - phi0 < -PI {
            phi += 2.0 * PI;
        }
        *p = (phi - phi0, z - z0);
    }
    let pts = &pts[..raw.len().min(M)];
    let (mut p_lo, mut p_hi, mut z_lo, mut z_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(p, z) in pts {
        (p_lo, p_hi, z_lo, z_hi) = (p_lo.min(p), p_hi.max(p), z_lo.min(z), z_hi.max(z));
    }
    if p_hi - p_lo > 0.5 * PI {
        return None;
    }
    let col_of = |p: f64| ((p + phi0 + PI) / (2.0 * PI) * f64::from(w)).floor() as i64;
    let row_of = |z: f64| {
        let y = ((z + z0).clamp(-1.0, 1.0).acos() / PI * f64::from(h)).floor() as i64;
        y.clamp(0, i64::from(h) - 1)
    };
    let (c0, c1) = (col_of(p_lo), col_of(p_hi));
    let (r0, r1) = (row_of(z_hi), row_of(z_lo));
    let col_phi = |c: i64| 2.0 * PI * c as f64 / f64::from(w) - PI - phi0;
    // Row r spans z in [cos(pi (r + 1) / h), cos(pi r / h)].
    let row_z = |r: i64| row_cos[r as usize] - z0;
    grid_overlaps::<M>(pts, (c0, c1), (r0, r1), col_phi, row_z, |c, r, area| {
        let x = c.rem_euclid(i64::from(w)) as usize;
        add(r as usize * w as usize + x, area);
    });
    Some([c0, c1, r0, r1])
}

/// Whether a probe texel flagged in `mask` lies within one texel of the span
/// `[c0, c1, r0, r1]` (columns wrap around); `row_any[r]` says whether row r has one
/// at all (most rows have none, so most footprints read no mask texel).
fn bright_near(mask: &[bool], row_any: &[bool], w: u32, h: u32, span: [i64; 4]) -> bool {
    let [c0, c1, r0, r1] = span;
    let (w, h) = (i64::from(w), i64::from(h));
    (r0 - 1..=r1 + 1)
        .filter(|r| (0..h).contains(r) && row_any[*r as usize])
        .any(|r| (c0 - 1..=c1 + 1).any(|c| mask[(r * w + c.rem_euclid(w)) as usize]))
}

/// [`area_resample`], and in the same pass (same overlaps, same lookups) the resample
/// of the probe with the texels flagged in `sparse` taken as black, for the fast path's
/// source. The second cube is `None` without a mask.
///
/// Each cube texel's footprint is a polygon in (phi, z = cos theta), where solid angle
/// is area and the probe's texels are rectangles: clipped against them it gives every
/// overlap's solid angle, exact up to the edges' chords; the sum is normalised by its
/// own total, so a constant probe is reproduced exactly. Near the poles, where the
/// polygon is not used, the texel is integrated exactly (`math::footprint`); with
/// `segments` 0 (an independent method for the tests) it is split into s x s sub-cells
/// with exact solid angles, each looked up at its centre.
#[must_use]
pub fn area_resample_masked(
    probe: &Equirect,
    size: u32,
    sparse: Option<&[bool]>,
    rule: AreaRule,
) -> (Cubemap, Option<Cubemap>) {
    let both = resample_texels(probe, size, sparse, rule, None);
    let full = Cubemap {
        size,
        texels: both.iter().map(|b| b.0).collect(),
    };
    let rest = sparse.map(|_| Cubemap {
        size,
        texels: both.iter().map(|b| b.1).collect(),
    });
    (full, rest)
}

/// [`area_resample_masked`] at the texels `which` (indices face-major, row-major) only,
/// in their order: (with, without the sparse set). The GPU backend hands the texels its
/// kernel leaves (the polar ones) to this.
#[must_use]
pub fn area_resample_at(
    probe: &Equirect,
    size: u32,
    sparse: Option<&[bool]>,
    rule: AreaRule,
    which: &[u32],
) -> Vec<([f32; 3], [f32; 3])> {
    resample_texels(probe, size, sparse, rule, Some(which))
}

fn resample_texels(
    probe: &Equirect,
    size: u32,
    sparse: Option<&[bool]>,
    rule: AreaRule,
    which: Option<&[u32]>,
) -> Vec<([f32; 3], [f32; 3])> {
    // The storage is matched once here, so the per-overlap lookup is inlined for each
    // kind (a match per lookup kept the overlap closure out of line: +12 % instructions).
    match probe.storage() {
        ProbeTexels::Rgbe(v) => {
            resample_texels_by(probe, |k| rgbe_texel(v[k]), size, sparse, rule, which)
        }
        ProbeTexels::Half(v) => {
            resample_texels_by(probe, |k| half_texel(v[k]), size, sparse, rule, which)
        }
        ProbeTexels::F32(v) => resample_texels_by(probe, |k| v[k], size, sparse, rule, which),
    }
}

fn resample_texels_by(
    probe: &Equirect,
    texel_of: impl Fn(usize) -> [f32; 3] + Sync,
    size: u32,
    sparse: Option<&[bool]>,
    rule: AreaRule,
    which: Option<&[u32]>,
) -> Vec<([f32; 3], [f32; 3])> {
    let base_s = (rule.density.max(1) * probe.width)
        .div_ceil(4 * size)
        .clamp(2, 64);
    let s = base_s;
    let cells = size * s;
    let n = f64::from(cells);
    // The sub-cells' exact solid angles are the same on all six faces, differences of the
    // face's area integral F at the grid's nodes; F is odd in each coordinate, so one
    // quadrant of nodes is tabulated once (up to 4M nodes, 32 MiB; beyond that each cell
    // computes its own). Only the polar texels use them.
    let coord = |k: u32| 2.0 * f64::from(k) / n - 1.0;
    let half = cells / 2;
    let quadrant: Vec<f64> = if rule.segments == 0
        && cells.is_multiple_of(2)
        && u64::from(half + 1).pow(2) <= 1 << 22
    {
        (0..(half + 1) * (half + 1))
            .into_par_iter()
            .map(|k| face_area_integral(coord(half + k % (half + 1)), coord(half + k / (half + 1))))
            .collect()
    } else {
        Vec::new()
    };
    let node = |k: u32, l: u32| -> f64 {
        if quadrant.is_empty() {
            return face_area_integral(coord(k), coord(l));
        }
        let (m, sm) = if k >= half {
            (k - half, 1.0)
        } else {
            (half - k, -1.0)
        };
        let (q, sq) = if l >= half {
            (l - half, 1.0)
        } else {
            (half - l, -1.0)
        };
        sm * sq * quadrant[(q * (half + 1) + m) as usize]
    };
    let row_cos: Vec<f64> = (0..=probe.height)
        .map(|r| (PI * f64::from(r) / f64::from(probe.height)).cos())
        .collect();
    let locator = EquirectLocator::new(probe.width, probe.height);
    let row_any: Vec<bool> = sparse.map_or_else(Vec::new, |m| {
        m.chunks(probe.width as usize)
            .map(|row| row.contains(&true))
            .collect()
    });
    // (phi, z) of every face's texel corners, (size + 1)^2 per face, when level 0 takes
    // 1 chord per edge (what every texel's polygon would compute for its 4 corners).
    let corner_table: Vec<(f64, f64)> = if rule.segments == 1 && which.is_none() {
        let s1 = size + 1;
        let tc = |k: u32| 2.0 * f64::from(k) / f64::from(size) - 1.0;
        (0..6 * s1 * s1)
            .into_par_iter()
            .map(|k| {
                let face = CubeFace::ALL[(k / (s1 * s1)) as usize];
                phi_z(face.direction(tc(k % s1), tc((k / s1) % s1)))
            })
            .collect()
    } else {
        Vec::new()
    };
    // The chords' misplaced area per texel (`math::footprint::chord_errors`).
    let chords = chord_errors(size);
    let texel = |k: u32| {
        let face = CubeFace::from_index((k / (size * size)) as usize).unwrap_or(CubeFace::PosX);
        let (i, j) = (k % size, (k / size) % size);
        let mut sum = Sums::default();
        let add = |sum: &mut Sums, idx: usize, dw: f64| {
            let t = texel_of(idx);
            let keep = sparse.is_none_or(|m| !m[idx]);
            for c in 0..3 {
                let v = f64::from(t[c]) * dw;
                sum.full[c] += v;
                if keep {
                    sum.rest[c] += v;
                }
            }
            sum.omega += dw;
            let m = t[0].max(t[1]).max(t[2]);
            sum.lo = sum.lo.min(m);
            sum.hi = sum.hi.max(m);
            if sum.last != idx {
                sum.texels += 1;
                sum.last = idx;
            }
        };
        let finish = |sum: Sums| {
            (
                sum.full.map(|v| (v / sum.omega) as f32),
                sum.rest.map(|v| (v / sum.omega) as f32),
            )
        };
        let tc = |k: u32| 2.0 * f64::from(k) / f64::from(size) - 1.0;
        let corners = [
            (tc(i), tc(j)),
            (tc(i + 1), tc(j)),
            (tc(i + 1), tc(j + 1)),
            (tc(i), tc(j + 1)),
        ];
        let polygon = |segments: u32, sum: &mut Sums| {
            if segments == 0 {
                return None;
            }
            // The polygon's points: 1 chord per edge reads the face's shared corner
            // table (the same values as computed here, once per node instead of 4x).
            let k = segments.clamp(1, 16) as usize;
            if k == 1 && !corner_table.is_empty() {
                let (f, s1) = (face.index(), size as usize + 1);
                let at = |a: u32, b: u32| corner_table[(f * s1 + b as usize) * s1 + a as usize];
                let raw = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                return polygon_overlaps::<4>(probe, &raw, &row_cos, |x, dw| add(sum, x, dw));
            }
            let mut raw = [(0.0f64, 0.0f64); 64];
            for e in 0..4 {
                let (a, b) = (corners[e], corners[(e + 1) % 4]);
                for s in 0..k {
                    let t = s as f64 / k as f64;
                    raw[e * k + s] =
                        phi_z(face.direction(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
            let raw = &raw[..4 * k];
            if k <= 2 {
                polygon_overlaps::<8>(probe, raw, &row_cos, |x, dw| add(sum, x, dw))
            } else {
                polygon_overlaps::<64>(probe, raw, &row_cos, |x, dw| add(sum, x, dw))
            }
        };
        // Where the chords' misplaced area (or the polar sub-cells' misplaced cells) meets
        // a contrast among the texels the footprint covers, the texel is integrated
        // exactly, its edges followed as the great-circle arcs they are
        // (`math::footprint`): wherever the bound on the error of the cheap rule exceeds
        // `rule.tolerance` of the texel's value, and near a bright texel of the plan's
        // sparse set (10^4-10^5 times the mean, perhaps just beyond the chords).
        let dirs = corners.map(|(a, b)| face.direction(a, b).normalize());
        let exact = |sum: &mut Sums| {
            *sum = Sums::default();
            exact_overlaps(&dirs, probe.width, &row_cos, |x, y, dw| {
                add(sum, (y * probe.width + x) as usize, dw);
            });
        };
        let value = |sum: &Sums| {
            let m = sum.full[0].max(sum.full[1]).max(sum.full[2]);
            m / sum.omega
        };
        if let Some(span) = polygon(rule.segments, &mut sum) {
            if sparse.is_some_and(|m| bright_near(m, &row_any, probe.width, probe.height, span)) {
                exact(&mut sum);
                return finish(sum);
            }
            // More chords where they suffice (k chords misplace 1 / k^2 of one's area),
            // exactly beyond `MAX_CHORDS`.
            let misplaced = rule.misplaced(&chords, face, i, j);
            let (lo, hi, v) = (sum.lo, sum.hi, value(&sum));
            if rule.needs_exact(misplaced, lo, hi, v) {
                let one = misplaced * f64::from(rule.segments.max(1)).powi(2);
                let k = (1..=MAX_CHORDS.trailing_zeros())
                    .map(|e| 1u32 << e)
                    .find(|&k| {
                        k > rule.segments && !rule.needs_exact(one / f64::from(k * k), lo, hi, v)
                    });
                match k {
                    Some(k) => {
                        sum = Sums::default();
                        polygon(k, &mut sum);
                    }
                    None => exact(&mut sum),
                }
            }
            return finish(sum);
        }
        // Near a pole, where phi degenerates and the probe's columns are thinner than any
        // sub-cell grid resolves, exactly: sub-cells looked up at their centres can step
        // over a bright texel altogether (a 0.14 deg sun 0.9 deg from the pole left a
        // face-256 texel at its sky, 10 % of the sun's energy gone from level 0 and its
        // mips 1-2 up to 4.7 % low), and what they read cannot bound what they missed.
        // Sub-cells remain only as `segments` 0's independent method.
        if rule.segments > 0 {
            exact(&mut sum);
            return finish(sum);
        }
        // Sub-cells (`segments` 0): s x s per texel, each looked up at its centre.
        let sub_cells = |s: u32, sum: &mut Sums| {
            let table = s == base_s;
            let n_s = f64::from(size * s);
            let coord_s = |k: u32| 2.0 * f64::from(k) / n_s - 1.0;
            let node_s = |k: u32, l: u32| {
                if table {
                    node(k, l)
                } else {
                    face_area_integral(coord_s(k), coord_s(l))
                }
            };
            // The texel's (s + 1)^2 nodes of F, fetched once.
            let s1 = (s + 1) as usize;
            let mut f = vec![0.0f64; s1 * s1];
            for b in 0..=s {
                for a in 0..=s {
                    f[b as usize * s1 + a as usize] = node_s(i * s + a, j * s + b);
                }
            }
            // Neighbouring sub-cells fall in the same or a neighbouring probe texel: each
            // lookup starts from the last one, in serpentine order.
            let mut guess = None;
            for sj in 0..s {
                for step in 0..s {
                    let si = if sj % 2 == 0 { step } else { s - 1 - step };
                    let (ci, cj) = (i * s + si, j * s + sj);
                    let (a, b) = (si as usize, sj as usize);
                    let dw = f[(b + 1) * s1 + a + 1] - f[(b + 1) * s1 + a] - f[b * s1 + a + 1]
                        + f[b * s1 + a];
                    let d = face.direction(
                        0.5 * (coord_s(ci) + coord_s(ci + 1)),
                        0.5 * (coord_s(cj) + coord_s(cj + 1)),
                    );
                    let (x, y) = match guess {
                        Some(g) => locator.locate(d, g),
                        None => {
                            direction_to_equirect_texel(d.normalize(), probe.width, probe.height)
                        }
                    };
                    guess = Some((x, y));
                    let idx = (y * probe.width + x) as usize;
                    add(sum, idx, dw);
                }
            }
        };
        sub_cells(base_s, &mut sum);
        // A probe texel boundary through s x s point sub-cells misplaces at most half a
        // row of them, 1 / (2 s) of the texel, for each of the texels it reaches.
        let misplaced = (f64::from(sum.texels) / (2.0 * f64::from(base_s))).min(1.0);
        if rule.needs_exact(misplaced, sum.lo, sum.hi, value(&sum)) {
            exact(&mut sum);
        }
        finish(sum)
    };
    match which {
        None => (0..6 * size * size).into_par_iter().map(texel).collect(),
        Some(ks) => ks.par_iter().map(|&k| texel(k)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sequence::SplitMix64;

    fn random_probe(w: u32, h: u32, seed: u64) -> Equirect {
        let mut rng = SplitMix64::new(seed);
        Equirect::from_f32(
            w,
            h,
            3,
            // Heavy-tailed: most texels dim, a few 1000x brighter (edges that matter).
            (0..w * h)
                .map(|_| {
                    let v = rng.next_f64();
                    let l = if v > 0.97 { 1000.0 * v } else { v } as f32;
                    [l, 0.5 * l, 1.0]
                })
                .collect(),
        )
    }

    fn rel_rmse(a: &Cubemap, b: &Cubemap) -> f64 {
        crate::compare::cube_error(a, b).rel_rmse
    }

    /// The footprint polygon converges to the same integral as ever finer sub-cells, an
    /// independent method (no shared code beyond the probe lookup).
    #[test]
    fn footprint_polygon_agrees_with_fine_sub_cells() {
        for (w, size) in [(64, 16), (128, 32), (32, 8)] {
            let probe = random_probe(w, w / 2, u64::from(w));
            let sub = |density| {
                area_resample_masked(
                    &probe,
                    size,
                    None,
                    AreaRule {
                        segments: 0,
                        density,
                        tolerance: f64::INFINITY,
                    },
                )
                .0
            };
            let poly = |segments| {
                area_resample_masked(
                    &probe,
                    size,
                    None,
                    AreaRule {
                        segments,
                        density: 64,
                        tolerance: f64::INFINITY,
                    },
                )
                .0
            };
            let fine = poly(16);
            // Sub-cells converge (as ~1/s) to the polygon's integral ...
            let e_sub: Vec<f64> = [16, 32, 64]
                .iter()
                .map(|&d| rel_rmse(&sub(d), &fine))
                .collect();
            // ... and the polygon converges as 1/segments^2.
            let e_poly: Vec<f64> = [2, 8].iter().map(|&k| rel_rmse(&poly(k), &fine)).collect();
            let e_sub4 = rel_rmse(&sub(4), &fine);
            println!("w={w} size={size}: sub-cells 16/32/64 {e_sub:?}, polygon 2/8 {e_poly:?}, sub-cells 4 {e_sub4:.2e}");
            assert!(
                e_sub[2] < e_sub[1] && e_sub[1] < e_sub[0] && e_sub[2] < 1.5e-2,
                "w={w}: {e_sub:?}"
            );
            assert!(
                e_poly[1] < 1e-3 && e_poly[0] < 0.1 * e_sub4,
                "w={w}: {e_poly:?} vs {e_sub4}"
            );
        }
    }

    #[test]
    fn footprint_polygon_reproduces_a_constant() {
        let probe = Equirect::from_f32(64, 32, 3, vec![[2.5, 1.0, 0.125]; 64 * 32]);
        let c = area_resample(&probe, 16);
        for t in &c.texels {
            for (v, want) in t.iter().zip([2.5f32, 1.0, 0.125]) {
                assert!((v - want).abs() <= 1e-6 * want, "{v} vs {want}");
            }
        }
    }
}

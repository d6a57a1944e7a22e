//! Level 0 at a sun: the box resample of a one-texel sun against an independent exact
//! integral, and a 50 000-nit 0.5 deg disc measured on every texel near it.
//!
//! The independent integral slices a cube texel's footprint by meridians: at azimuth
//! phi the footprint (a convex spherical quad, the intersection of the four half-spaces
//! of its edges' great circles) meets the meridian in one arc [theta_lo, theta_hi],
//! found in closed form per edge; in (phi, z = cos theta) solid angle is area, so the
//! overlap with a probe texel [phi_a, phi_b] x [z_c, z_d] is the phi-integral of the
//! length of [cos theta_hi, cos theta_lo] within [z_c, z_d], by composite
//! Gauss-Legendre. No chords, no polygon clipping: nothing shared with the code under
//! test but the conventions (`math::direction`).

use glam::DVec3;
use iblbake::backend::Backend;
use iblbake::math::direction::{equirect_texel_direction, CubeFace};
use iblbake::math::quadrature::GaussLegendre;
use iblbake::plan::fast::{FastPlan, Preset};
use iblbake::plan::source::split_sun;
use iblbake::plan::specular::{RoughnessMapping, SpecularPlan};
use iblbake::texture::{Cubemap, Equirect};
use std::f64::consts::PI;

/// The inward edge normals of cube texel (i, j) of a face of size n.
fn edge_normals(face: CubeFace, i: u32, j: u32, n: u32) -> [DVec3; 4] {
    let tc = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let c = [
        face.direction(tc(i), tc(j)),
        face.direction(tc(i + 1), tc(j)),
        face.direction(tc(i + 1), tc(j + 1)),
        face.direction(tc(i), tc(j + 1)),
    ];
    let centre = c[0] + c[1] + c[2] + c[3];
    std::array::from_fn(|k| {
        let m = c[k].cross(c[(k + 1) % 4]);
        if m.dot(centre) < 0.0 {
            -m
        } else {
            m
        }
    })
}

/// z = cos theta range of the footprint on the meridian at `phi`, if it meets it.
fn meridian_z(normals: &[DVec3; 4], phi: f64) -> Option<(f64, f64)> {
    let e = DVec3::new(phi.cos(), 0.0, phi.sin());
    let (mut lo, mut hi) = (0.0f64, PI);
    for m in normals {
        // d(theta) = sin(theta) e + cos(theta) y; m.d = A sin + B cos >= 0.
        let (a, b) = (m.dot(e), m.y);
        let t0 = (-b).atan2(a).rem_euclid(PI);
        let rising = a * t0.cos() - b * t0.sin() > 0.0;
        if rising {
            lo = lo.max(t0);
        } else {
            hi = hi.min(t0);
        }
    }
    (lo < hi).then(|| (hi.cos(), lo.cos()))
}

/// The exact mean radiance of `probe` over cube texel (face, i, j) of size n.
fn exact_texel(probe: &Equirect, face: CubeFace, i: u32, j: u32, n: u32) -> f64 {
    let normals = edge_normals(face, i, j, n);
    let (w, h) = (probe.width, probe.height);
    let centre = face.direction(
        (2.0 * f64::from(i) + 1.0) / f64::from(n) - 1.0,
        (2.0 * f64::from(j) + 1.0) / f64::from(n) - 1.0,
    );
    let phi_c = centre.z.atan2(centre.x);
    // Every column within 4 texel widths of the centre's azimuth (the test keeps away
    // from the poles, where that would not cover the footprint).
    let reach =
        4.0 * (PI / 2.0 / f64::from(n)) / (1.0 - (centre.y / centre.length()).powi(2)).sqrt();
    let col = |p: f64| ((p + PI) / (2.0 * PI) * f64::from(w)).floor() as i64;
    // Break the phi axis at the probe's column boundaries and at the footprint's corner
    // azimuths: an edge can lie along a meridian (on the +-Z faces every column edge
    // does), where the arc's length jumps; between breaks the integrand is smooth up to
    // kinks where an arc end crosses a row, so composite Gauss-Legendre converges.
    let tc = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let mut breaks: Vec<f64> = (col(phi_c - reach)..=col(phi_c + reach) + 1)
        .map(|c| 2.0 * PI * c as f64 / f64::from(w) - PI)
        .collect();
    for (a, b) in [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)] {
        let d = face.direction(tc(a), tc(b));
        let mut p = d.z.atan2(d.x);
        if p - phi_c > PI {
            p -= 2.0 * PI;
        } else if p - phi_c < -PI {
            p += 2.0 * PI;
        }
        breaks.push(p);
    }
    breaks.sort_by(f64::total_cmp);
    let gl = GaussLegendre::new(8);
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for pair in breaks.windows(2) {
        let (pa, pb) = (pair[0], pair[1]);
        if pb - pa < 1e-15 {
            continue;
        }
        let x = col(0.5 * (pa + pb)).rem_euclid(i64::from(w)) as u32;
        let pieces = 16;
        for k in 0..pieces {
            let (qa, qb) = (
                pa + (pb - pa) * f64::from(k) / f64::from(pieces),
                pa + (pb - pa) * f64::from(k + 1) / f64::from(pieces),
            );
            for (t, wt) in gl.points(qa, qb) {
                let Some((z0, z1)) = meridian_z(&normals, t) else {
                    continue;
                };
                den += wt * (z1 - z0);
                let row =
                    |z: f64| ((z.clamp(-1.0, 1.0).acos() / PI * f64::from(h)) as u32).min(h - 1);
                for y in row(z1)..=row(z0) {
                    let (zc, zd) = (
                        (PI * f64::from(y + 1) / f64::from(h)).cos(),
                        (PI * f64::from(y) / f64::from(h)).cos(),
                    );
                    let len = z1.min(zd) - z0.max(zc);
                    if len > 0.0 {
                        num += wt * len * f64::from(probe.texel((y * w + x) as usize)[0]);
                    }
                }
            }
        }
    }
    // The machinery's own check: the footprint's area is the texel's exact solid angle.
    let omega = iblbake::math::solid_angle::cube_texel_solid_angle(i, j, n);
    assert!(
        (den / omega - 1.0).abs() < 1e-10,
        "meridian area {den:e} vs {omega:e}"
    );
    num / den
}

fn sparse_mask(probe: &Equirect, face_size: u32) -> Vec<bool> {
    let plan = SpecularPlan::new(face_size, 8, RoughnessMapping::Linear).unwrap();
    split_sun(probe, &FastPlan::new(&plan, Preset::Default).bright).0
}

/// Level 0 of `probe` at face `n` by the default preset's rule, with the plan's sparse
/// set (refined near it and where the chords' error bound meets a contrast), and by the
/// cheap rule alone (no sparse set, no tolerance: never refined): the test sees the
/// difference.
fn level0_both(probe: &Equirect, n: u32) -> (Cubemap, Cubemap) {
    let mask = sparse_mask(probe, n);
    let rule = FastPlan::new(
        &SpecularPlan::new(n, 8, RoughnessMapping::Linear).unwrap(),
        Preset::Default,
    )
    .area;
    let (got, _) = Backend::Cpu
        .area_resample_masked(probe, n, Some(&mask), rule)
        .unwrap();
    let cheap = iblbake::plan::fast::AreaRule {
        tolerance: f64::INFINITY,
        ..rule
    };
    let (coarse, _) = Backend::Cpu
        .area_resample_masked(probe, n, None, cheap)
        .unwrap();
    (got, coarse)
}

#[test]
fn level0_of_a_one_texel_sun_matches_the_exact_integral() {
    let (w, h, n) = (256u32, 128u32, 64u32);
    let sun = (77u32, 40u32);
    let l = 1.0e6f32;
    let probe = Equirect::from_f32(
        w,
        h,
        3,
        (0..w * h)
            .map(|k| {
                if (k % w, k / w) == sun {
                    [l; 3]
                } else {
                    [0.0; 3]
                }
            })
            .collect(),
    );
    let mask = sparse_mask(&probe, n);
    assert!(
        mask[(sun.1 * w + sun.0) as usize],
        "the sun is in the sparse set"
    );
    let d = equirect_texel_direction(sun.0, sun.1, w, h);
    let (face, ci, cj) = iblbake::math::direction::direction_to_cube_texel(d, n);
    let (got, coarse) = level0_both(&probe, n);
    let (mut worst, mut worst_coarse, mut lit) = (0.0f64, 0.0f64, 0);
    for dj in -2i64..=2 {
        for di in -2i64..=2 {
            let (i, j) = (i64::from(ci) + di, i64::from(cj) + dj);
            if !(0..i64::from(n)).contains(&i) || !(0..i64::from(n)).contains(&j) {
                continue;
            }
            let (i, j) = (i as u32, j as u32);
            let want = exact_texel(&probe, face, i, j, n);
            let k = got.index(face, i, j);
            let (g, c) = (f64::from(got.texels[k][0]), f64::from(coarse.texels[k][0]));
            // Relative to the texel's own value where the sun covers a visible part of it
            // (at least 1e-3 of the texel), else relative to the sun's radiance.
            let scale = if want > 1e-3 * f64::from(l) {
                lit += 1;
                want
            } else {
                f64::from(l)
            };
            worst = worst.max((g - want).abs() / scale);
            worst_coarse = worst_coarse.max((c - want).abs() / scale);
        }
    }
    println!(
        "one-texel sun, {lit} lit texels: worst error {worst:.2e} refined, {worst_coarse:.2e} unrefined"
    );
    assert!(lit >= 1);
    assert!(worst <= 1e-4, "refined level 0: {worst:e}");
    assert!(
        worst_coarse > 1e-4,
        "the unrefined rule should miss the bar: {worst_coarse:e}"
    );
}

#[test]
fn level0_of_a_bright_disc_is_exact_on_every_texel_near_it() {
    // A 50 000-nit disc of 0.5 deg diameter on a dim sky, 1024 x 512, into a 256 cube, at
    // 20 deg elevation, at 8 deg from the zenith (footprint polygons) and at 4.4 deg
    // (exact, the polar rule): the stratum is every texel within 4 texels of the
    // disc's centre (where all the error was).
    for y in [0.35, 0.99, 0.997] {
        bright_disc(DVec3::new(
            0.6 * (1.0f64 - y * y).sqrt(),
            y,
            -0.8 * (1.0f64 - y * y).sqrt(),
        ));
    }
}

fn bright_disc(sun: DVec3) {
    let (w, h, n) = (1024u32, 512u32, 256u32);
    let cos_r = (0.25f64.to_radians()).cos();
    let probe = Equirect::from_f32(
        w,
        h,
        3,
        (0..w * h)
            .map(|k| {
                let d = equirect_texel_direction(k % w, k / w, w, h);
                if d.dot(sun) > cos_r {
                    [5.0e4; 3]
                } else {
                    [0.2 + 0.3 * d.y.max(0.0) as f32; 3]
                }
            })
            .collect(),
    );
    let (got, coarse) = level0_both(&probe, n);
    let (face, ci, cj) = iblbake::math::direction::direction_to_cube_texel(sun, n);
    let (mut se, mut se_coarse, mut sw, mut count) = (0.0f64, 0.0f64, 0.0f64, 0);
    for dj in -4i64..=4 {
        for di in -4i64..=4 {
            let (i, j) = ((i64::from(ci) + di) as u32, (i64::from(cj) + dj) as u32);
            let want = exact_texel(&probe, face, i, j, n);
            let g = f64::from(got.texels[got.index(face, i, j)][0]);
            let c = f64::from(coarse.texels[got.index(face, i, j)][0]);
            se += (g - want).powi(2);
            se_coarse += (c - want).powi(2);
            sw += want.powi(2);
            count += 1;
        }
    }
    let (rel_rmse, coarse_rmse) = ((se / sw).sqrt(), (se_coarse / sw).sqrt());
    println!(
        "0.5 deg 50 000-nit disc at y = {:.3}, {count} texels around it: level-0 rel-RMSE {rel_rmse:.2e} refined, {coarse_rmse:.2e} unrefined",
        sun.y
    );
    assert!(rel_rmse <= 3e-3, "y = {}: {rel_rmse:e}", sun.y);
}

#[test]
fn level0_of_the_shipped_probes_is_exact_near_their_bright_texels() {
    // Every cube texel within one texel of a sparse (bright) probe texel, at most 1500 of
    // them (every k-th), at the default face size.
    let n = 256u32;
    for name in crate::util::PROBES {
        let mut probe = iblbake::io::read_probe(&crate::util::testdata(name)).unwrap();
        iblbake::bake::probe::prepare(&mut probe, std::path::Path::new(name), false).unwrap();
        let mask = sparse_mask(&probe, n);
        let (got, coarse) = level0_both(&probe, n);
        let mut stratum = std::collections::BTreeSet::new();
        for (k, _) in mask.iter().enumerate().filter(|(_, &b)| b) {
            let (x, y) = (k as u32 % probe.width, k as u32 / probe.width);
            let d = equirect_texel_direction(x, y, probe.width, probe.height);
            let (face, i, j) = iblbake::math::direction::direction_to_cube_texel(d, n);
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (i, j) = (i64::from(i) + di, i64::from(j) + dj);
                    if (0..i64::from(n)).contains(&i) && (0..i64::from(n)).contains(&j) {
                        stratum.insert((face.index(), i as u32, j as u32));
                    }
                }
            }
        }
        let step = stratum.len().div_ceil(1500).max(1);
        let (mut se, mut se_coarse, mut sw, mut count) = (0.0f64, 0.0f64, 0.0f64, 0);
        for &(f, i, j) in stratum.iter().step_by(step) {
            let face = CubeFace::ALL[f];
            let centre = face.direction(
                (2.0 * f64::from(i) + 1.0) / f64::from(n) - 1.0,
                (2.0 * f64::from(j) + 1.0) / f64::from(n) - 1.0,
            );
            // The meridian slices here need the footprint away from a pole.
            if (centre.y / centre.length()).abs() > 0.99 {
                continue;
            }
            let want = exact_texel(&probe, face, i, j, n);
            let k = got.index(face, i, j);
            let (g, c) = (f64::from(got.texels[k][0]), f64::from(coarse.texels[k][0]));
            se += (g - want).powi(2);
            se_coarse += (c - want).powi(2);
            sw += want.powi(2);
            count += 1;
        }
        if count == 0 {
            println!("{name}: no bright texels");
            continue;
        }
        let (e, ec) = ((se / sw).sqrt(), (se_coarse / sw).sqrt());
        println!(
            "{name}: {count} texels near its {} bright texels: level-0 rel-RMSE {e:.2e} refined, {ec:.2e} unrefined",
            mask.iter().filter(|&&b| b).count()
        );
        assert!(e <= 3e-3, "{name}: {e:e}");
    }
}

/// Level 0 of a small sun near a pole that the sparse set does not take (a larger sun
/// elsewhere sets the mean): a 0.14 deg disc 0.9 deg from the south pole, on a 512 x 256
/// probe, whose light lies in polar columns thinner than the sub-cells that once read
/// them (one face-256 texel read pure sky: 10 % of the sun's energy gone, mip 1 4.7 %
/// low; family seed 1798144627). Every texel within 1.7 deg of it, against the
/// checker's meridian slices, each within the default's level-0 tolerance.
#[test]
fn level0_of_a_small_polar_sun_below_the_sparse_bar_is_exact() {
    use iblbake::bench::checker::exact_level0_texel;
    use iblbake::bench::family::{Disc, Member, Place};
    use iblbake::math::direction::cube_texel_direction;
    let (w, h, n) = (512u32, 256u32, 256u32);
    let south = DVec3::new(0.012524, -0.999878, -0.009287).normalize();
    let m = Member {
        name: "polar-dim".into(),
        seed: 0,
        width: w,
        height: h,
        sky: [1.0; 3],
        discs: vec![
            Disc {
                dir: south,
                radius: 0.002364,
                radiance: [761.6, 709.7, 675.8],
                aureole: 0.0,
                place: Place::South,
            },
            Disc {
                dir: DVec3::new(0.0485, 0.9986, -0.0189).normalize(),
                radius: 0.06713,
                radiance: [42545.8, 42219.1, 28547.3],
                aureole: 0.0,
                place: Place::North,
            },
        ],
        strip: None,
    };
    let probe = m.probe();
    let mask = sparse_mask(&probe, n);
    let got = level0_both(&probe, n).0;
    let tolerance = iblbake::plan::fast::LEVEL0_SHARE * Preset::Default.tolerance();
    let (mut worst, mut count, mut lit) = (0.0f64, 0, 0);
    for face in CubeFace::ALL {
        for j in 0..n {
            for i in 0..n {
                if cube_texel_direction(face, i, j, n).angle_between(south) > 0.03 {
                    continue;
                }
                count += 1;
                let want = exact_level0_texel(&probe, face, i, j, n);
                lit += usize::from(want[0] > 10.0);
                let g = got.get(face, i, j);
                for c in 0..3 {
                    worst = worst.max((f64::from(g[c]) - want[c]).abs() / want[c]);
                }
            }
        }
    }
    let sparse_near = (0..w * h).filter(|&k| {
        mask[k as usize] && equirect_texel_direction(k % w, k / w, w, h).angle_between(south) < 0.03
    });
    println!(
        "small polar sun: {count} texels ({lit} lit), worst {worst:.2e} (tolerance {tolerance:e})"
    );
    assert_eq!(
        sparse_near.count(),
        0,
        "the small sun is below the sparse bar"
    );
    assert!(lit > 0);
    assert!(
        worst <= tolerance,
        "worst texel {worst:e} over {tolerance:e}"
    );
}

/// Level 0 exact at the poles: a 1 deg disc of 10^4 x the sky at 0-10 deg from either
/// pole, every texel within 1.5 deg of its centre against the checker's independent
/// integral (`bench::checker::exact_level0_texel`, meridian slices; at a pole every
/// meridian), each within the level-0 tolerance, at two probe and face sizes.
#[test]
#[ignore = "slow: a reference integral over every polar texel (minutes)"]
fn level0_is_exact_around_both_poles() {
    use iblbake::bench::checker::exact_level0_texel;
    use iblbake::bench::family::{Disc, Member, Place};
    use iblbake::math::direction::cube_texel_direction;
    let tolerance = iblbake::plan::fast::LEVEL0_TOLERANCE;
    let mut worst_all = 0.0f64;
    for (w, h, n) in [(1024u32, 512u32, 256u32), (512, 256, 128)] {
        for from_pole in [0.0f64, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0] {
            for south in [false, true] {
                let t = from_pole.to_radians();
                let y = if south { -t.cos() } else { t.cos() };
                let dir = DVec3::new(t.sin() * 0.6, y, t.sin() * 0.8).normalize();
                let m = Member {
                    name: "polar".into(),
                    seed: 0,
                    width: w,
                    height: h,
                    sky: [1.0; 3],
                    discs: vec![Disc {
                        dir,
                        radius: 1f64.to_radians(),
                        radiance: [1e4, 0.8e4, 0.6e4],
                        aureole: 0.0,
                        place: if south { Place::South } else { Place::North },
                    }],
                    strip: None,
                };
                let probe = m.probe();
                let cube = level0_both(&probe, n).0;
                let (mut worst, mut count) = (0.0f64, 0);
                for face in CubeFace::ALL {
                    for j in 0..n {
                        for i in 0..n {
                            let d = cube_texel_direction(face, i, j, n);
                            if d.angle_between(dir) > 1.5f64.to_radians() {
                                continue;
                            }
                            count += 1;
                            let want = exact_level0_texel(&probe, face, i, j, n);
                            let got = cube.get(face, i, j);
                            for c in 0..3 {
                                let e = (f64::from(got[c]) - want[c]).abs() / want[c];
                                worst = worst.max(e);
                            }
                        }
                    }
                }
                println!(
                    "{w}x{h} face {n}, disc {from_pole} deg from the {} pole: {count} texels, worst {worst:.2e}",
                    if south { "south" } else { "north" }
                );
                assert!(count > 0);
                assert!(
                    worst <= tolerance,
                    "{w}x{h} face {n}, {from_pole} deg from the {} pole: {worst:e}",
                    if south { "south" } else { "north" }
                );
                worst_all = worst_all.max(worst);
            }
        }
    }
    println!("worst texel over every case: {worst_all:.2e} (tolerance {tolerance:e})");
}

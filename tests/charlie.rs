//! The Charlie (sheen) cube against an independent brute-force Charlie prefilter (f64,
//! every probe texel summed with the normalised kernel at its centre, or on mip 0 the
//! great circle perpendicular to R walked exactly through the probe's texel grid: every
//! crossing of a meridian or a parallel, sorted), per mip and on both backends;
//! and the analytic furnace (a constant environment c gives c on every mip).

use crate::gpu::probe_from;
use iblbake::backend::Backend;
use iblbake::bench::charlie::CharlieReference;
use iblbake::compare::cube_error;
use iblbake::math::solid_angle::equirect_texel_solid_angle;
use iblbake::plan::charlie::{ring_cells, CharliePlan};
use iblbake::plan::fast::{FastPlan, Preset};
use iblbake::plan::source::split_sun;
use iblbake::plan::specular::{RoughnessMapping, SpecularPlan};
use iblbake::texture::{Cubemap, Equirect};

/// What the bake hands the Charlie chain for `probe` at face `face` (the default's
/// plan): the pyramid and the sparse set, level 0's rest, its ring cells and the plan.
struct ChainInputs {
    pyramid: iblbake::plan::source::SourcePyramid,
    sun: iblbake::plan::source::SourceSet,
    tree: iblbake::plan::sparse::SparseTree,
    rest: Cubemap,
    cells: Vec<iblbake::plan::charlie::RingCell>,
    charlie: CharliePlan,
}

fn chain_inputs(probe: &Equirect, face: u32) -> ChainInputs {
    let plan = SpecularPlan::new(face, 8, RoughnessMapping::Linear).unwrap();
    let fast = FastPlan::new(&plan, Preset::Default);
    let (sparse, sun) = split_sun(probe, &fast.bright);
    let pyramid = iblbake::backend::cpu::specular::source_pyramid(probe, &sparse, fast.source_size);
    let (top, rest) = iblbake::backend::cpu::resample::area_resample_masked(
        probe,
        face,
        Some(&sparse),
        fast.area,
    );
    let rest = rest.unwrap();
    let cells = ring_cells(&top, &rest);
    let tree = iblbake::plan::sparse::SparseTree::new(&sun);
    let charlie = CharliePlan::new(
        &plan,
        pyramid.sizes()[0],
        pyramid.sizes().len(),
        fast.ring_tolerance,
        fast.aggregate,
    );
    ChainInputs {
        pyramid,
        sun,
        tree,
        rest,
        cells,
        charlie,
    }
}

/// Every Charlie mip of `probe` as the bake computes it (face `face` down to 8).
fn charlie_products(probe: &Equirect, face: u32, backend: &Backend) -> Vec<Cubemap> {
    let c = chain_inputs(probe, face);
    let src = backend.sources(&c.pyramid, &c.sun, &c.tree).unwrap();
    c.charlie
        .levels
        .iter()
        .map(|l| backend.charlie_level(&src, &c.rest, &c.cells, l).unwrap())
        .collect()
}

/// Asserts <= 1 % rel-RMSE on every mip from `first` on (the mips before it are
/// printed only).
fn check_against_reference(
    probe: &Equirect,
    face: u32,
    backend: &Backend,
    what: &str,
    first: usize,
) {
    let got = charlie_products(probe, face, backend);
    let plan = SpecularPlan::new(face, 8, RoughnessMapping::Linear).unwrap();
    let reference = CharlieReference::new(probe, face);
    let mut worst = Vec::new();
    for (m, (cube, level)) in got.iter().zip(&plan.levels).enumerate() {
        let want = reference.cube(cube.size, level.perceptual_roughness);
        let e = cube_error(cube, &want);
        eprintln!(
            "charlie {what} {}: mip {m} (r = {:.3}) rel-RMSE {:.4} %, p99 {:.3} %",
            backend.label(),
            level.perceptual_roughness,
            100.0 * e.rel_rmse,
            100.0 * e.p99_rel
        );
        worst.push(e.rel_rmse);
    }
    for (m, e) in worst.iter().enumerate().skip(first) {
        assert!(*e <= 0.01, "{what} mip {m}: rel-RMSE {e} > 1 %");
    }
}

/// A synthetic sky with a small, very bright sun (a few texels).
fn sun_probe() -> Equirect {
    let sun = glam::DVec3::new(0.3, 0.8, -0.5).normalize();
    probe_from(256, 128, |d| {
        if d.dot(sun) > 0.9995 {
            [4e4, 3.6e4, 3e4]
        } else {
            let sky = 0.5 + 0.5 * d.y.max(0.0);
            [(0.2 * sky) as f32, (0.3 * sky) as f32, sky as f32]
        }
    })
}

/// The shipped apartment probe, box-averaged down to 256 x 128 (the same radiance
/// function at a size the brute force finishes in seconds).
fn small_real_probe() -> Equirect {
    let path = crate::util::testdata("pmndrs_apartment.exr");
    let bytes = std::fs::read(&path).unwrap();
    let p = iblbake::io::decode_probe(&path, &bytes).unwrap();
    let (w, h) = (256u32, 128u32);
    let (fx, fy) = (p.width / w, p.height / h);
    let mut texels = vec![[0.0f32; 3]; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0.0f64; 3];
            let mut wsum = 0.0;
            for yy in y * fy..(y + 1) * fy {
                let dw = equirect_texel_solid_angle(yy, p.width, p.height);
                for xx in x * fx..(x + 1) * fx {
                    let t = p.texel((yy * p.width + xx) as usize);
                    for c in 0..3 {
                        acc[c] += dw * f64::from(t[c]);
                    }
                    wsum += dw;
                }
            }
            texels[(y * w + x) as usize] = acc.map(|v| (v / wsum) as f32);
        }
    }
    Equirect::from_f32(w, h, 3, texels)
}

backend_test!(furnace_gives_c_on_every_mip, |backend: &Backend| {
    let c = [0.75f32, 2.0, 1e3];
    let probe = probe_from(64, 32, |_| c);
    for (m, cube) in charlie_products(&probe, 32, backend).iter().enumerate() {
        for t in &cube.texels {
            for ch in 0..3 {
                assert!(
                    (t[ch] / c[ch] - 1.0).abs() < 2e-5,
                    "mip {m}: {t:?} vs {c:?}"
                );
            }
        }
    }
});

backend_test!(matches_brute_force_with_a_sun, |backend: &Backend| {
    check_against_reference(&sun_probe(), 32, backend, "sun", 0);
});

backend_test!(matches_brute_force_on_a_real_probe, |backend: &Backend| {
    check_against_reference(&small_real_probe(), 32, backend, "apartment", 0);
});

/// Face 256, where the rests are summed coarser and upsampled (`CharlieLevel::passes`:
/// mip 0's ring at 128, mip 1's lobe at 32) and the sparse set's part added per texel:
/// every mip against the brute force at 512 seeded random texels and at the brightest
/// 1 % (`bench::charlie`), <= 1 % rel-RMSE on both and p99 <= 2 %.
fn check_sampled_at_256(probe: &Equirect, backend: &Backend, what: &str) {
    let face = 256;
    let plan = SpecularPlan::new(face, 8, RoughnessMapping::Linear).unwrap();
    let got = charlie_products(probe, face, backend);
    let charlie = CharliePlan::new(&plan, 128, 5, 5e-3, 1e-3);
    assert!(
        charlie.levels[0].rest_size < face && charlie.levels[1].rest_size < charlie.levels[1].size,
        "face 256 no longer splits mips 0 and 1: the test would not see the split"
    );
    let reference = CharlieReference::new(probe, face);
    for (m, (cube, level)) in got.iter().zip(&plan.levels).enumerate() {
        let r = level.perceptual_roughness;
        let [random, bright] = reference.check(cube, r, 512, 7 + m as u64);
        eprintln!(
            "charlie {what} {} face 256 mip {m}: random {:.4} % (p99 {:.3} %), brightest {:.4} %",
            backend.label(),
            100.0 * random.rel_rmse,
            100.0 * random.p99_rel,
            100.0 * bright.rel_rmse
        );
        assert!(random.rel_rmse <= 0.01, "{what} mip {m}: {random:?}");
        assert!(
            bright.rel_rmse <= 0.01,
            "{what} mip {m} brightest: {bright:?}"
        );
        assert!(random.p99_rel <= 0.02, "{what} mip {m}: p99 {random:?}");
    }
}

backend_test!(
    matches_brute_force_at_face_256_with_a_sun,
    |backend: &Backend| {
        check_sampled_at_256(&sun_probe(), backend, "sun");
    }
);

backend_test!(
    matches_brute_force_at_face_256_on_a_real_probe,
    |backend: &Backend| {
        check_sampled_at_256(&small_real_probe(), backend, "apartment");
    }
);

/// The two backends agree texel by texel on every Charlie mip at face 256 with a sun
/// (mip 0's ring in its split passes, the cells per tile, the lobes): within the
/// default's tolerance, 0.5 % of the texel (f32 rounding in different orders, and mip
/// 0's check of its upsampled rest may then redo a cell and its neighbours on one
/// backend and not the other, which moves them by the upsample's error there, on this
/// probe ~0.1 %; a pass left out or a tile's cells misread is ~100 %).
#[test]
#[ignore = "gpu: the GPU backend (an adapter; lavapipe in CI)"]
fn cpu_and_gpu_agree_at_face_256_with_a_sun() {
    let Some(gpu) = crate::gpu::gpu_or_skip(module_path!()) else {
        return;
    };
    let probe = sun_probe();
    let cpu = charlie_products(&probe, 256, &crate::gpu::CPU);
    let got = charlie_products(&probe, 256, gpu);
    for (m, (a, b)) in cpu.iter().zip(&got).enumerate() {
        let mut worst = (0.0f32, 0usize);
        for (k, (x, y)) in a.texels.iter().zip(&b.texels).enumerate() {
            for c in 0..3 {
                let d = (x[c] - y[c]).abs() / x[c].abs().max(1e-6);
                if d > worst.0 {
                    worst = (d, k);
                }
            }
        }
        let k = worst.1;
        eprintln!(
            "charlie cpu/gpu mip {m}: worst {:.2e} at texel {k} ({:?} vs {:?})",
            worst.0, a.texels[k], b.texels[k]
        );
        assert!(worst.0 <= 5e-3, "mip {m}: texel {k} differs by {}", worst.0);
    }
}

/// The default's Charlie cube on a fresh draw of the generated sun family
/// (`bench::family`: discs at poles, seams, cube edges and corners, strips, suns holding
/// up to 99.9 % of the energy), at face 256 where mip 0's ring and mip 1's lobe are
/// summed coarser and upsampled: every mip <= 1 % rel-RMSE against the brute force at
/// 512 seeded random texels and at the brightest 1 % (where a sun's ring or lobe
/// lands), and p99 per texel <= 1 %. The seed is printed (rerun with `IBLBAKE_FAMILY`).
#[test]
#[ignore = "slow: ~60 s, generated probes against the f64 brute force"]
fn the_default_holds_on_a_fresh_seeded_family() {
    let (seed, count) = crate::util::family_seed(2);
    eprintln!("charlie family seed {seed}, {count} members (rerun: IBLBAKE_FAMILY={seed},{count})");
    let face = 256;
    let plan = SpecularPlan::new(face, 8, RoughnessMapping::Linear).unwrap();
    let mut failures = Vec::new();
    for m in iblbake::bench::family::family(seed, count, &[(512, 256)]) {
        let probe = m.probe();
        let got = charlie_products(&probe, face, &crate::gpu::CPU);
        let reference = CharlieReference::new(&probe, face);
        for (mip, (cube, level)) in got.iter().zip(&plan.levels).enumerate() {
            let r = level.perceptual_roughness;
            let [random, bright] = reference.check(cube, r, 512, seed ^ mip as u64);
            eprintln!(
                "  {:44} mip {mip}: random {:.3} % (p99 {:.3} %), brightest {:.3} % (p99 {:.3} %)",
                m.name,
                100.0 * random.rel_rmse,
                100.0 * random.p99_rel,
                100.0 * bright.rel_rmse,
                100.0 * bright.p99_rel
            );
            let worst = random.rel_rmse.max(bright.rel_rmse);
            let p99 = random.p99_rel.max(bright.p99_rel);
            if worst > 0.01 || p99 > 0.01 {
                failures.push(format!(
                    "{} mip {mip}: rel-RMSE {:.3} % p99 {:.3} %",
                    m.name,
                    100.0 * worst,
                    100.0 * p99
                ));
            }
        }
    }
    assert!(failures.is_empty(), "seed {seed}:\n{}", failures.join("\n"));
}

/// Mip 0 at face 512, its rest walked at 128 and upsampled 4x (the factor where the
/// upsample's check matters most), on the shipped studio probe (softbox edges and
/// fittings: compact features of the rest, each a ridge as narrow as itself in the
/// ring): against the rest walked at every texel (exact to ~0.003 % against the sorted
/// ring, `bench::charlie::exact_ring`) plus the same sparse arcs, at a seeded quarter of
/// the cube's texels, p99 per texel within the default's tolerance (0.5 %) and fewer
/// than 1 in 1000 texels over 1 %. With the check texel in each cell's middle and no
/// neighbours failed, p99 read 1.0 % and 1 % of texels were over 1 % (one 54 % off).
#[test]
#[ignore = "slow: ~25 s, the studio's mip 0 at face 512 and a quarter of it walked"]
fn mip0_upsampled_4x_holds_the_tolerance_between_its_checks() {
    use iblbake::backend::cpu;
    use iblbake::plan::charlie::{CharliePart, RingWalk};
    let path = crate::util::testdata("blender_studio.exr");
    let bytes = std::fs::read(&path).unwrap();
    let probe = iblbake::io::decode_probe(&path, &bytes).unwrap();
    let face = 512;
    let c = chain_inputs(&probe, face);
    let src = crate::gpu::CPU
        .sources(&c.pyramid, &c.sun, &c.tree)
        .unwrap();
    let level = &c.charlie.levels[0];
    assert_eq!(
        level.size / level.rest_size,
        4,
        "mip 0 is no longer upsampled 4x"
    );
    let got = crate::gpu::CPU
        .charlie_level(&src, &c.rest, &c.cells, level)
        .unwrap();
    let walk = RingWalk::new(&c.rest);
    let arcs = cpu::charlie::prefilter_charlie(
        &c.pyramid,
        &c.sun,
        &c.tree,
        Some(&walk),
        &c.cells,
        level,
        CharliePart::Sun,
    );
    let mut rng = iblbake::math::sequence::SplitMix64::new(0x51DE);
    let list: Vec<u32> = (0..6 * face * face)
        .filter(|_| rng.next_u64().is_multiple_of(4))
        .collect();
    let walked = cpu::charlie::ring_list(&walk, level, &list);
    let lum = |t: [f32; 3]| {
        (0..3)
            .map(|c| iblbake::texture::equirect::LUMINANCE[c] * f64::from(t[c]))
            .sum::<f64>()
    };
    let mut rel: Vec<f64> = list
        .iter()
        .zip(&walked)
        .map(|(&k, w)| {
            let a = arcs.texels[k as usize];
            let want = lum([w[0] + a[0], w[1] + a[1], w[2] + a[2]]);
            (lum(got.texels[k as usize]) - want).abs() / want.abs().max(1e-30)
        })
        .collect();
    rel.sort_by(f64::total_cmp);
    let p99 = rel[rel.len() * 99 / 100];
    let over = rel.iter().filter(|&&e| e > 0.01).count() as f64 / rel.len() as f64;
    eprintln!(
        "studio mip 0 at 512 from 128: p99 {:.3} %, {:.3} % of texels over 1 %, max {:.2} %",
        100.0 * p99,
        100.0 * over,
        100.0 * rel[rel.len() - 1]
    );
    assert!(p99 <= Preset::Default.tolerance(), "p99 {p99}");
    assert!(over < 1e-3, "{over} of the texels over 1 %");
}

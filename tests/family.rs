//! The generated family of adversarial suns (`bench::family`) against the default.

use iblbake::backend::Backend;
use iblbake::bench::checker::{self, check_mip};
use iblbake::bench::family::{self, Member};
use iblbake::plan::settings::{BakeOptions, BakeSettings, Output};

fn bake(
    probe: &iblbake::texture::Equirect,
    opts: BakeOptions,
) -> iblbake::bake::compute::BakeProducts {
    let settings = BakeSettings::build(&opts).unwrap();
    let report = |_p: iblbake::bake::stage::Progress| {};
    let mut clock = iblbake::bake::stage::StageClock::new(0, &report);
    iblbake::bake::compute::compute(
        probe,
        &settings,
        &Backend::Cpu,
        &|_| unreachable!(),
        &mut clock,
    )
    .unwrap()
}

/// The default holds its tolerance on a fresh draw of the family every run: the seed is
/// the clock's unless `IBLBAKE_FAMILY=seed,count` names one (and more members), and is
/// printed, so a failure is reproducible. Every mip, every stratum (the texels within
/// reach of a sun included), rel-RMSE and p99 per texel, against the independent checker;
/// level 0 at every checked texel.
#[test]
#[ignore = "slow: ~50 s, three generated probes against the f64 checker"]
fn the_default_holds_its_tolerance_on_a_fresh_seeded_family() {
    let (seed, count) = crate::util::family_seed(3);
    let tolerance = iblbake::plan::fast::Preset::Default.tolerance();
    eprintln!("family seed {seed}, {count} members (rerun: IBLBAKE_FAMILY={seed},{count})");
    let mut failures = Vec::new();
    for m in family::family(seed, count, &[(512, 256)]) {
        let probe = m.probe();
        let opts = BakeOptions {
            outputs: vec![Output::Specular],
            ..BakeOptions::default()
        };
        let settings = BakeSettings::build(&opts).unwrap();
        let p = bake(&probe, opts);
        for (lvl, cube) in p.specular.iter().enumerate() {
            let alpha = settings.plan.levels[lvl].alpha;
            let c = check_mip(&m, &probe, cube, lvl, alpha, checker::Counts::TEST);
            let worst = [
                c.bright.map_or(0.0, |e| e.rel_rmse),
                c.random.rel_rmse,
                c.grid.rel_rmse,
            ]
            .into_iter()
            .fold(0.0, f64::max);
            eprintln!(
                "  {:44} mip {lvl}: worst stratum {:.3}% p99 {:.3}% max {:.3}%",
                m.name,
                100.0 * worst,
                100.0 * c.p99,
                100.0 * c.max
            );
            // Level 0's rule bounds every texel (`AreaRule`): held at its largest error,
            // where one texel that read pure sky beside a polar sun hid in the p99.
            if worst > tolerance || c.p99 > tolerance || (lvl == 0 && c.max > tolerance) {
                failures.push(format!(
                    "{} mip {lvl}: rel-RMSE {:.3}% p99 {:.3}% max {:.3}% over {:.2}%",
                    m.name,
                    100.0 * worst,
                    100.0 * c.p99,
                    100.0 * c.max,
                    100.0 * tolerance
                ));
            }
        }
    }
    assert!(failures.is_empty(), "seed {seed}:\n{}", failures.join("\n"));
}

#[test]
#[ignore = "diagnostic: IBLBAKE_FAMILY=seed,count prints the family's errors"]
fn family_report() {
    let spec = std::env::var("IBLBAKE_FAMILY").unwrap_or_else(|_| "1,6".into());
    let mut it = spec.split(',').map(|s| s.parse::<u64>().unwrap());
    let (seed, count) = (it.next().unwrap(), it.next().unwrap());
    let sizes: Vec<(u32, u32)> = match std::env::var("IBLBAKE_FAMILY_SIZES") {
        Ok(s) => s
            .split(';')
            .map(|p| {
                let mut q = p.split('x').map(|v| v.parse().unwrap());
                (q.next().unwrap(), q.next().unwrap())
            })
            .collect(),
        Err(_) => vec![(512, 256), (1024, 512)],
    };
    for m in family::family(seed, count as usize, &sizes) {
        let probe = m.probe();
        let quality = match std::env::var("IBLBAKE_FAMILY_QUALITY").as_deref() {
            Ok("reference") => iblbake::plan::settings::Quality::Reference,
            Ok("high") => iblbake::plan::settings::QualityName::High.into(),
            Ok("draft") => iblbake::plan::settings::QualityName::Draft.into(),
            _ => iblbake::plan::settings::QualityName::Default.into(),
        };
        // IBLBAKE_FAMILY_KNOBS="sun_ratio=64,aggregate=0": the default's knobs, changed.
        let quality = match std::env::var("IBLBAKE_FAMILY_KNOBS") {
            Ok(spec) => {
                let mut k = iblbake::plan::fast::Preset::Default.knobs();
                for kv in spec.split(',') {
                    let (key, v) = kv.split_once('=').unwrap();
                    let v: f64 = v.parse().unwrap();
                    match key {
                        "sun_ratio" => k.sun_ratio = v,
                        "aggregate" => k.aggregate = v,
                        "tolerance" => k.tolerance = v,
                        "per_lobe" => k.per_lobe = v,
                        "cone_lobes" => k.cone_lobes = v,
                        "min_near_ratio" => k.min_near_ratio = v,
                        _ => panic!("unknown knob {key}"),
                    }
                }
                iblbake::plan::settings::Quality::Custom(k)
            }
            Err(_) => quality,
        };
        let opts = BakeOptions {
            outputs: vec![Output::Specular],
            quality,
            ..BakeOptions::default()
        };
        let settings = BakeSettings::build(&opts).unwrap();
        let p = bake(&probe, opts);
        let mips: Vec<usize> = std::env::var("IBLBAKE_FAMILY_MIPS").map_or_else(
            |_| (0..p.specular.len()).collect(),
            |v| v.split(',').map(|x| x.parse().unwrap()).collect(),
        );
        for (lvl, cube) in p.specular.iter().enumerate() {
            if !mips.contains(&lvl) {
                continue;
            }
            let alpha = settings.plan.levels[lvl].alpha;
            let t = std::time::Instant::now();
            let c = check_mip(&m, &probe, cube, lvl, alpha, checker::Counts::TEST);
            eprintln!(
                "{:40} mip {lvl} bright {:7.3}% random {:7.3}% grid {:7.3}% p99 {:7.3}%",
                m.name,
                100.0 * c.bright.map_or(0.0, |e| e.rel_rmse),
                100.0 * c.random.rel_rmse,
                100.0 * c.grid.rel_rmse,
                100.0 * c.p99
            );
            eprintln!("  (checked in {:.1} s)", t.elapsed().as_secs_f64());
            if std::env::var("IBLBAKE_FAMILY_WORST").is_ok() {
                print_worst(&m, &probe, cube, lvl, alpha);
            }
        }
        let _: &Member = &m;
    }
}

#[test]
#[ignore = "diagnostic: the worst level-0 texels of one member"]
fn level0_worst_texels() {
    use iblbake::bench::checker::exact_level0_texel;
    let seed: u64 = std::env::var("IBLBAKE_MEMBER")
        .unwrap_or_else(|_| "22".into())
        .parse()
        .unwrap();
    let m = Member::draw(seed, &[(512, 256), (2048, 1024)]);
    let probe = m.probe();
    let opts = BakeOptions {
        outputs: vec![Output::Specular],
        ..BakeOptions::default()
    };
    let p = bake(&probe, opts);
    let cube = &p.specular[0];
    let (bright, _, _) = checker::strata(
        &m,
        cube.size,
        0.0,
        checker::Counts {
            bright: 100000,
            random: 0,
            grid: 1,
        },
        0,
    );
    let mut v: Vec<(f64, String)> = bright
        .iter()
        .map(|&(f, i, j)| {
            let want = exact_level0_texel(&probe, f, i, j, cube.size);
            let got = cube.get(f, i, j);
            let lum = |t: [f64; 3]| 0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2];
            let g = lum(got.map(f64::from));
            let w = lum(want);
            let n = cube.size;
            let tc = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
            let c = [
                (tc(i), tc(j)),
                (tc(i + 1), tc(j)),
                (tc(i + 1), tc(j + 1)),
                (tc(i), tc(j + 1)),
            ]
            .map(|(a, b)| f.direction(a, b).normalize());
            let rz: Vec<f64> = (0..=probe.height)
                .map(|r| (std::f64::consts::PI * f64::from(r) / f64::from(probe.height)).cos())
                .collect();
            let (mut num, mut den) = (0.0, 0.0);
            iblbake::math::footprint::exact_overlaps(&c, probe.width, &rz, |x, y, a| {
                let t = probe.texel((y * probe.width + x) as usize);
                num += a * lum(t.map(f64::from));
                den += a;
            });
            let sub = if (g - w).abs() / w > 0.015 {
                for s in [256u32, 1024, 4096] {
                    let (mut sn, mut sd) = (0.0, 0.0);
                    let cc = |k: u32| 2.0 * f64::from(k) / f64::from(n * s) - 1.0;
                    for b in 0..s {
                        for a in 0..s {
                            let (ci, cj) = (i * s + a, j * s + b);
                            let om = iblbake::math::solid_angle::cube_rect_solid_angle(
                                cc(ci),
                                cc(ci + 1),
                                cc(cj),
                                cc(cj + 1),
                            );
                            let d = f
                                .direction(0.5 * (cc(ci) + cc(ci + 1)), 0.5 * (cc(cj) + cc(cj + 1)))
                                .normalize();
                            let (x, y) = iblbake::math::direction::direction_to_equirect_texel(
                                d,
                                probe.width,
                                probe.height,
                            );
                            sn += om
                                * lum(probe.texel((y * probe.width + x) as usize).map(f64::from));
                            sd += om;
                        }
                    }
                    eprintln!("  sub {s}: {:.4}", sn / sd);
                }
                0.0
            } else {
                0.0
            };
            (
                (g - w).abs() / w,
                format!(
                    "{} ({i},{j}) got {g:.4} want {w:.4} exact {:.4} sub512 {sub:.4} dir {:?}",
                    f.name(),
                    num / den,
                    iblbake::math::direction::cube_texel_direction(f, i, j, cube.size)
                ),
            )
        })
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!("{} {} texels", m.name, v.len());
    for (e, s) in v.iter().take(8) {
        eprintln!("{:.4}% {s}", 100.0 * e);
    }
    eprintln!("{:?}", m.discs);
}

#[test]
#[ignore = "diagnostic: IBLBAKE_PROBE=testdata/x.hdr prints the default's errors against the checker"]
fn probe_report() {
    use iblbake::bench::checker::{checker_values, Counts};
    use iblbake::compare::sampled_error;
    let path =
        std::env::var("IBLBAKE_PROBE").unwrap_or_else(|_| "testdata/blender_sunset.hdr".into());
    let mut probe = iblbake::io::read_probe(std::path::Path::new(&path)).unwrap();
    iblbake::bake::probe::prepare(&mut probe, std::path::Path::new(&path), false).unwrap();
    let opts = BakeOptions {
        outputs: vec![Output::Specular],
        ..BakeOptions::default()
    };
    let settings = BakeSettings::build(&opts).unwrap();
    let p = bake(&probe, opts);
    let m = Member {
        name: path.clone(),
        seed: 5,
        width: probe.width,
        height: probe.height,
        sky: [1.0; 3],
        discs: vec![],
        strip: None,
    };
    for (lvl, cube) in p.specular.iter().enumerate().skip(1) {
        let alpha = settings.plan.levels[lvl].alpha;
        let (_, random, grid) = checker::strata(
            &m,
            cube.size,
            0.0,
            Counts {
                bright: 0,
                random: 600,
                grid: 10,
            },
            9,
        );
        let at: Vec<_> = random.into_iter().chain(grid).collect();
        let want = checker_values(&probe, lvl, cube.size, alpha, &at);
        let e = sampled_error(cube, &at, &want);
        eprintln!(
            "{path} mip {lvl}: rel-RMSE {:.4}% p99 {:.4}% max ratio {:.4}",
            100.0 * e.rel_rmse,
            100.0 * e.p99_rel,
            e.max_ratio
        );
    }
}

/// `--tolerance` sets the fast path's tolerance directly: a preset's own tolerance gives
/// the preset's plan, one outside the accepted range or with `--quality reference` is one
/// line naming the flag and the limit, exit 2.
#[test]
fn tolerance_sets_the_plan_and_is_refused_out_of_range() {
    use iblbake::plan::fast::Preset;
    use iblbake::plan::settings::Quality;
    for p in Preset::ALL {
        let by_tolerance = BakeSettings::build(&BakeOptions {
            tolerance: Some(p.tolerance()),
            ..BakeOptions::default()
        })
        .unwrap();
        let by_preset = BakeSettings::build(&BakeOptions {
            quality: Quality::Fast(p),
            ..BakeOptions::default()
        })
        .unwrap();
        assert_eq!(by_tolerance.fast, by_preset.fast, "{p:?}");
    }
    let dir = crate::util::test_dir("tolerance_cli");
    let probe = crate::util::testdata("pmndrs_apartment.exr");
    for (args, want) in [
        (vec!["--tolerance", "0.5"], "between 0.0001 and 0.1"),
        (vec!["--tolerance", "0"], "between 0.0001 and 0.1"),
        (vec!["--tolerance", "NaN"], "between 0.0001 and 0.1"),
        (
            vec!["--tolerance", "0.01", "--quality", "reference"],
            "reference",
        ),
    ] {
        let mut all = vec!["bake", probe.to_str().unwrap(), "-o", "out"];
        all.extend(args.iter().copied());
        let out = crate::util::iblbake(&all, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("--tolerance") && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(!dir.join("out").exists(), "{args:?} wrote output");
    }
}

/// The ten texels of a mip's strata with the largest relative luminance error, with
/// their directions and the suns', for `family_report` under `IBLBAKE_FAMILY_WORST`.
fn print_worst(
    m: &Member,
    probe: &iblbake::texture::Equirect,
    cube: &iblbake::texture::Cubemap,
    lvl: usize,
    alpha: f64,
) {
    use iblbake::math::direction::cube_texel_direction;
    let reach = if lvl == 0 { 0.0 } else { 6.0 * alpha };
    let (b, r, g) = checker::strata(m, cube.size, reach, checker::Counts::TEST, m.seed);
    let all: Vec<_> = [b, r, g].concat();
    let want = checker::checker_values(probe, lvl, cube.size, alpha, &all);
    let lum = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mut errs: Vec<(f64, usize)> = all
        .iter()
        .zip(&want)
        .enumerate()
        .map(|(k, (&(f, i, j), w))| {
            let got = lum(cube.get(f, i, j).map(f64::from));
            ((got - lum(*w)) / lum(*w), k)
        })
        .collect();
    errs.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    for d in &m.discs {
        eprintln!(
            "  disc {:?} radius {:.4} place {:?}",
            d.dir, d.radius, d.place
        );
    }
    if let Some(s) = &m.strip {
        eprintln!(
            "  strip phi {:.4?} theta {:.4?} radiance {:.3?}",
            s.phi, s.theta, s.radiance
        );
    }
    for &(e, k) in errs.iter().take(10) {
        let (f, i, j) = all[k];
        let d = cube_texel_direction(f, i, j, cube.size);
        eprintln!(
            "  {:+.3}% at {f:?} ({i},{j}) dir {d:.4} want {:.4}",
            100.0 * e,
            lum(want[k])
        );
    }
}

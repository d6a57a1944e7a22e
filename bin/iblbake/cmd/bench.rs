//! `iblbake bench`: time against error, written as a dated report folder.

use anyhow::Result;
use iblbake::backend::BackendChoice;
use iblbake::plan::fast::Preset;
use iblbake::plan::settings::Quality;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Probes to bench (default: the three in testdata/). Each narrower than 2048 is
    /// also benched nearest-upsampled to 2048x1024, the target case.
    probes: Vec<PathBuf>,
    /// Report folder (default: docs/bench/<date>-<cores>cpu-<arch>).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Timed runs per point, after one warm-up run.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// The presets only (no sweep).
    #[arg(long)]
    quick: bool,
    /// Skip the scaling series (face 64..2048, probe 1024x512..8192x4096).
    #[arg(long)]
    no_scaling: bool,
    /// Another iblbake binary to time side by side with this one (as processes).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Only the generated sun family: SEED,COUNT members at 512x256 and 1024x512, every
    /// preset, every mip against the independent checker, written to family.md in the
    /// report folder (minutes per member).
    #[arg(long, value_name = "SEED,COUNT", value_parser = parse_family)]
    family: Option<(u64, usize)>,
    /// Only the size axis: bytes, encode time and decoded error per cube format x zstd
    /// level of the sunset's (else the first probe's) specular cube at face 256 and
    /// 1024 (64 with --quick), into <output>-formats.
    #[arg(long)]
    formats: bool,
    /// Only the Charlie (sheen) cube: per probe, preset (draft, default) and face (128,
    /// 256, 512), every mip's median time beside its error against the brute force,
    /// written to charlie.md in the report folder.
    /// With --family SEED,COUNT: the family's members (512x256 and 1024x512) after the
    /// probes.
    #[arg(long, conflicts_with = "formats")]
    charlie: bool,
    /// With --formats or --charlie: the faces to run instead (comma-separated).
    #[arg(long, value_delimiter = ',')]
    face: Vec<u32>,
}

/// The generated family's probe sizes (`--family`).
const FAMILY_SIZES: &[(u32, u32)] = &[(512, 256), (1024, 512)];

/// `--family SEED,COUNT`.
fn parse_family(spec: &str) -> std::result::Result<(u64, usize), String> {
    let bad = || format!("want SEED,COUNT (e.g. 1,6), got {spec:?}");
    let (seed, count) = spec.split_once(',').ok_or_else(bad)?;
    Ok((
        seed.trim().parse().map_err(|_| bad())?,
        count.trim().parse().map_err(|_| bad())?,
    ))
}

/// One section's report, `name` in the report folder, under `title` and the run's
/// provenance.
fn write_section(
    cfg: &iblbake::bench::BenchConfig,
    name: &str,
    title: &str,
    text: &str,
    say: &dyn Fn(&str),
) -> Result<()> {
    std::fs::create_dir_all(&cfg.out)?;
    let path = cfg.out.join(name);
    std::fs::write(
        &path,
        format!(
            "# {title}\n\nCommand: `{}`; commit {}; {}.\n\n{text}",
            cfg.command, cfg.commit, cfg.machine
        ),
    )?;
    say(&format!("wrote {}", iblbake::error::show_path(&path)));
    Ok(())
}

pub fn run(args: &Args) -> Result<()> {
    use iblbake::bench::provenance;
    if args.runs == 0 {
        anyhow::bail!("invalid --runs 0: need at least one timed run");
    }
    let probes = if args.probes.is_empty() {
        iblbake::bench::cases::DEFAULT_PROBES
            .iter()
            .map(|p| PathBuf::from("testdata").join(p))
            .collect()
    } else {
        args.probes.clone()
    };
    for p in &probes {
        if !p.is_file() {
            anyhow::bail!("{}: no such probe", iblbake::error::show_path(p));
        }
    }
    if let Some(b) = &args.baseline {
        if !b.is_file() {
            anyhow::bail!("{}: no such baseline binary", iblbake::error::show_path(b));
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let machine_id = format!("{cores}cpu-{}", std::env::consts::ARCH);
    let out = args.output.clone().unwrap_or_else(|| {
        PathBuf::from("docs/bench").join(format!("{}-{machine_id}", provenance::today()))
    });
    let cache_dir = iblbake::bake::lut_cache::default_dir()
        .unwrap_or_else(|| PathBuf::from("target"))
        .join("bench");
    let cfg = iblbake::bench::BenchConfig {
        probes,
        out,
        runs: args.runs,
        quick: args.quick,
        scaling: !args.no_scaling,
        this_binary: std::env::current_exe().ok(),
        baseline: args.baseline.clone(),
        cache_dir,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        commit: provenance::commit(&std::env::current_dir()?),
        machine: format!("{machine_id} ({cpu}, {cores} threads, release build)"),
    };
    // The GPU backend is benched too when an adapter opens (a software one included:
    // its figures say what it is).
    if args.charlie {
        use iblbake::bench::charlie::CharlieInput;
        let say = |line: &str| crate::out::say(&format!("bench: {line}\n"));
        let faces = if args.face.is_empty() {
            vec![128, 256, 512]
        } else {
            args.face.clone()
        };
        let mut inputs: Vec<CharlieInput> =
            cfg.probes.iter().cloned().map(CharlieInput::File).collect();
        if let Some((seed, count)) = args.family {
            inputs.extend(
                iblbake::bench::family::family(seed, count, FAMILY_SIZES)
                    .into_iter()
                    .map(CharlieInput::Member),
            );
        }
        let text = iblbake::bench::charlie::charlie_section(
            &inputs,
            &[Preset::Draft, Preset::Default],
            &faces,
            args.runs.min(3),
            &say,
        )?;
        return write_section(&cfg, "charlie.md", "Charlie run", &text, &say);
    }
    if let Some((seed, count)) = args.family {
        let say = |line: &str| crate::out::say(&format!("bench: {line}\n"));
        let text = iblbake::bench::family_run::family_section(seed, count, FAMILY_SIZES, &say)?;
        return write_section(&cfg, "family.md", "Family run", &text, &say);
    }
    let gpu = iblbake::backend::select(BackendChoice::Gpu, Quality::Fast(Preset::Default))
        .ok()
        .map(|s| s.backend);
    let say = |line: &str| crate::out::say(&format!("bench: {line}\n"));
    if args.formats {
        return formats(&cfg, gpu.as_ref(), args.quick, &args.face, &say);
    }
    let report = iblbake::bench::run(&cfg, gpu.as_ref(), &say)?;
    iblbake::bench::write_report(&cfg, &report)?;
    say(&format!("wrote {}", iblbake::error::show_path(&cfg.out)));
    Ok(())
}

/// `iblbake bench --formats`: the size axis (`iblbake::bench::formats`), written after
/// each face (the 1024 reference takes long on a small machine).
fn formats(
    cfg: &iblbake::bench::BenchConfig,
    gpu: Option<&iblbake::backend::Backend>,
    quick: bool,
    given: &[u32],
    say: &dyn Fn(&str),
) -> Result<()> {
    use iblbake::bench::formats;
    let source = cfg
        .probes
        .iter()
        .find(|p| p.ends_with("blender_sunset.hdr"))
        .unwrap_or(&cfg.probes[0]);
    let faces: &[u32] = match (given, quick) {
        ([_, ..], _) => given,
        ([], true) => &[64],
        ([], false) => &[256, 1024],
    };
    let out = PathBuf::from(format!("{}-formats", cfg.out.display()));
    std::fs::create_dir_all(&out)?;
    let gpu_name = gpu.map_or_else(|| "none".to_string(), iblbake::backend::Backend::label);
    let mut rows = Vec::new();
    for &face in faces {
        rows.extend(formats::run(source, &[face], &cfg.cache_dir, gpu, say)?);
        std::fs::write(out.join("raw.csv"), formats::csv(&rows))?;
        std::fs::write(
            out.join("summary.md"),
            format!(
                "# Size beside time and error: {}\n\n`{}` at {} ({}); GPU: {gpu_name}.\n\n{}",
                iblbake::error::show_path(source),
                cfg.command,
                cfg.commit,
                cfg.machine,
                formats::table(&rows)
            ),
        )?;
        say(&format!("wrote {}", iblbake::error::show_path(&out)));
    }
    Ok(())
}

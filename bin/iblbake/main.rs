//! The `iblbake` binary: parse, validate, act; map errors to exit codes (0 success or
//! broken pipe, 2 error), printing the error chain on one line.

mod args;

use anyhow::{Context, Result};
use args::{Cli, Command, CubeFormat, LutFormat};
use clap::Parser;
use iblbake::bake::lut::{LutPlan, LutVariant, MAX_SIZE};
use iblbake::io::ktx2::KtxFormat;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid" while probing for a
    // Wayland display we never use; a build log should not see that. Set before any
    // thread exists.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            for cause in err.chain() {
                if let Some(io) = cause.downcast_ref::<std::io::Error>() {
                    if io.kind() == std::io::ErrorKind::BrokenPipe {
                        return ExitCode::SUCCESS;
                    }
                }
            }
            eprintln!("iblbake: error: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { probe, json } => info(&probe, json),
        Command::Bake {
            probe,
            output,
            size,
            min_face,
            irradiance_size,
            roughness_map,
            format,
            outputs,
            quality,
            sanitize,
            json,
            backend,
            no_lut_cache,
        } => {
            use iblbake::bake::pipeline::{BakeSettings, OutputSet, Quality};
            use iblbake::bake::plan::{RoughnessMapping, SpecularPlan};
            // Validate every argument before reading the probe.
            let mapping: RoughnessMapping = roughness_map.parse()?;
            let plan = SpecularPlan::new(size, min_face, mapping)?;
            if irradiance_size == 0 || irradiance_size > MAX_SIZE {
                anyhow::bail!(
                    "invalid --irradiance-size {irradiance_size}: must be 1..={MAX_SIZE}"
                );
            }
            let mut settings = BakeSettings {
                face_size: size,
                min_face,
                irradiance_size,
                mapping,
                format: match format {
                    CubeFormat::Rgba16f => KtxFormat::Rgba16f,
                    CubeFormat::Rgba32f => KtxFormat::Rgba32f,
                    CubeFormat::Rgb9e5 => KtxFormat::Rgb9e5,
                    CubeFormat::B10g11r11 => KtxFormat::B10g11r11,
                },
                outputs: outputs.parse::<OutputSet>()?,
                quality: quality.parse::<Quality>()?,
                sanitize,
                backend: "cpu".into(),
            };
            check_output_folder(&output)?;
            let gpu = open_backend(backend.as_deref(), settings.quality)?;
            if let Some(ctx) = &gpu {
                settings.backend = format!("gpu: {}", ctx.adapter);
            }
            // Progress on stderr only when it is a terminal: a build system sees nothing.
            let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let done = std::cell::Cell::new(0usize);
            let total = expected_stages(&settings, &plan);
            let progress = |stage: &str| {
                if tty {
                    done.set(done.get() + 1);
                    let n = done.get().min(total);
                    let bar: String = (0..20)
                        .map(|k| if k * total < 20 * n { '#' } else { '.' })
                        .collect();
                    eprint!("\r\x1b[2K[{bar}] {n}/{total} {stage}");
                }
            };
            let cache = if no_lut_cache {
                None
            } else {
                iblbake::io::lut_cache::default_dir()
            };
            let run = iblbake::io::bake::run_bake(
                &probe,
                &output,
                &settings,
                &plan,
                cache.as_deref(),
                &progress,
                gpu.as_ref(),
            );
            if tty {
                eprintln!();
            }
            let iblbake::io::bake::BakeRun {
                products,
                files,
                warnings,
                source_hash: hash,
                probe_report,
            } = run?;
            for w in &warnings {
                eprintln!("iblbake: warning: {w}");
            }
            if json {
                let v = serde_json::json!({
                    "probe": probe.display().to_string(),
                    "source_sha256": hash,
                    "settings": settings.describe(),
                    "backend": gpu.as_ref().map_or_else(
                        || serde_json::json!({"kind": "cpu"}),
                        |c| serde_json::json!({"kind": "gpu", "adapter": c.adapter}),
                    ),
                    "files": files,
                    "stage_seconds": products.stage_seconds,
                    "probe_report": probe_report,
                    "warnings": warnings,
                });
                println!("{}", serde_json::to_string_pretty(&v)?);
            }
            Ok(())
        }
        Command::Bench {
            probes,
            output,
            runs,
            quick,
            no_scaling,
            baseline,
        } => bench(probes, output, runs, quick, no_scaling, baseline),
        Command::Lut {
            variant,
            size,
            output,
            format,
            zstd,
            backend,
        } => {
            // Validate everything before any work.
            let variant: LutVariant = variant.parse()?;
            let (w, h) = args::parse_size(&size, MAX_SIZE).map_err(anyhow::Error::msg)?;
            iblbake::io::Container::from_path(&output)?;
            check_output_folder(&output)?;
            let format = match format {
                LutFormat::Rg16f => KtxFormat::Rg16f,
                LutFormat::Rg32f => KtxFormat::Rg32f,
            };
            let plan = LutPlan::new(w, h, variant)?;
            let (lut, computed_on) = match open_backend(
                backend.as_deref(),
                iblbake::bake::pipeline::Quality::Fast(iblbake::bake::fast::Preset::Default),
            )? {
                Some(ctx) => (
                    iblbake::backend::gpu::brdf_lut::brdf_lut(&ctx, &plan)?,
                    format!("gpu: {}", ctx.adapter),
                ),
                None => (
                    iblbake::backend::cpu::brdf_lut::brdf_lut(&plan),
                    "cpu".into(),
                ),
            };
            let mut metadata = iblbake::bake::metadata::lut_metadata(&plan, format.name());
            metadata.insert("iblbake.backend".into(), computed_on);
            iblbake::io::write_lut(&output, &lut, &metadata, format, zstd)
                .with_context(|| format!("writing the {variant} LUT"))?;
            Ok(())
        }
    }
}

/// Opens the GPU for `--backend` (`flag`; `None` when not given, which means auto):
/// `auto` falls back to the CPU, saying why in one info line when the flag was given or
/// stderr is a terminal (a build system running the default sees nothing), `gpu`
/// fails. The reference quality always runs on the CPU (f64).
fn open_backend(
    flag: Option<&str>,
    quality: iblbake::bake::pipeline::Quality,
) -> Result<Option<iblbake::backend::gpu::GpuContext>> {
    use iblbake::backend::BackendChoice;
    let choice: BackendChoice = flag.unwrap_or("auto").parse()?;
    let announce = flag.is_some() || std::io::IsTerminal::is_terminal(&std::io::stderr());
    if choice == BackendChoice::Cpu {
        return Ok(None);
    }
    if quality == iblbake::bake::pipeline::Quality::Reference {
        if choice == BackendChoice::Gpu {
            anyhow::bail!(
                "--quality reference runs on the CPU only (f64); use --backend cpu or auto"
            );
        }
        return Ok(None);
    }
    match iblbake::backend::gpu::GpuContext::open() {
        // A software rasteriser (lavapipe, WARP) is slower than the CPU backend itself:
        // `auto` takes only real GPUs; `gpu` takes whatever opens.
        Ok(ctx) if choice == BackendChoice::Auto && ctx.adapter.device_type == "Cpu" => {
            if announce {
                eprintln!(
                "iblbake: info: baking on the CPU: the only GPU adapter, {}, is a software rasteriser (use --backend gpu to force it)",
                ctx.adapter.name
            );
            }
            Ok(None)
        }
        Ok(ctx) => Ok(Some(ctx)),
        Err(e) if choice == BackendChoice::Auto => {
            if announce {
                eprintln!("iblbake: info: baking on the CPU: {e}");
            }
            Ok(None)
        }
        Err(e) => Err(e.into()),
    }
}

/// `iblbake bench`.
fn bench(
    probes: Vec<std::path::PathBuf>,
    output: Option<std::path::PathBuf>,
    runs: usize,
    quick: bool,
    no_scaling: bool,
    baseline: Option<std::path::PathBuf>,
) -> Result<()> {
    use std::path::PathBuf;
    if runs == 0 {
        anyhow::bail!("invalid --runs 0: need at least one timed run");
    }
    let probes = if probes.is_empty() {
        [
            "blender_studio.exr",
            "blender_sunset.hdr",
            "pmndrs_apartment.exr",
        ]
        .iter()
        .map(|p| PathBuf::from("testdata").join(p))
        .collect()
    } else {
        probes
    };
    for p in &probes {
        if !p.is_file() {
            anyhow::bail!("{}: no such probe", p.display());
        }
    }
    if let Some(b) = &baseline {
        if !b.is_file() {
            anyhow::bail!("{}: no such baseline binary", b.display());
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
    let date = std::process::Command::new("date")
        .arg("+%Y-%m-%d")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| "undated".into());
    let commit = std::process::Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|c| !c.is_empty())
        .unwrap_or_else(|| "unknown".into());
    let machine_id = format!("{cores}cpu-{}", std::env::consts::ARCH);
    let out =
        output.unwrap_or_else(|| PathBuf::from("docs/bench").join(format!("{date}-{machine_id}")));
    let cache_dir = iblbake::io::lut_cache::default_dir()
        .unwrap_or_else(|| PathBuf::from("target"))
        .join("bench");
    let cfg = iblbake::io::bench::BenchConfig {
        probes,
        out,
        runs,
        quick,
        scaling: !no_scaling,
        this_binary: std::env::current_exe().ok(),
        baseline,
        cache_dir,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        commit,
        machine: format!("{machine_id} ({cpu}, {cores} threads, release build)"),
    };
    // The GPU backend is benched too when an adapter opens (a software one included:
    // its figures say what it is).
    let gpu = iblbake::backend::gpu::GpuContext::open().ok();
    let report = iblbake::io::bench::run(&cfg, gpu.as_ref(), &|line| eprintln!("bench: {line}"))?;
    iblbake::io::bench::write_report(&cfg, &report)?;
    eprintln!("bench: wrote {}", cfg.out.display());
    Ok(())
}

/// Number of progress steps `compute` reports for these settings.
fn expected_stages(
    settings: &iblbake::bake::pipeline::BakeSettings,
    plan: &iblbake::bake::plan::SpecularPlan,
) -> usize {
    use iblbake::bake::pipeline::{Output, Quality};
    let o = &settings.outputs;
    let cubes = o.has(Output::Specular) || o.has(Output::Irradiance);
    let fast_pyramid = usize::from(cubes && settings.quality != Quality::Reference);
    let spec = if o.has(Output::Specular) {
        plan.levels.len()
    } else {
        0
    };
    fast_pyramid
        + spec
        + usize::from(o.has(Output::Irradiance))
        + usize::from(o.has(Output::Sh) || o.has(Output::Manifest))
        + if o.has(Output::Lut) { 2 } else { 0 }
}

/// Fails before any work if the output's folder does not exist.
fn check_output_folder(output: &std::path::Path) -> Result<()> {
    match output.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            anyhow::bail!(
                "{}: folder {} does not exist",
                output.display(),
                dir.display()
            )
        }
        _ => Ok(()),
    }
}

fn info(path: &std::path::Path, json: bool) -> Result<()> {
    let probe = iblbake::io::read_probe(path)?;
    let s = probe.stats();
    let mut out = std::io::stdout().lock();
    if json {
        let v = serde_json::json!({
            "file": path.display().to_string(),
            "width": probe.width,
            "height": probe.height,
            "channels": probe.source_channels,
            "min": s.min, "max": s.max, "mean": s.mean,
            "nan_texels": s.nan_texels,
            "pos_inf_texels": s.pos_inf_texels,
            "neg_inf_texels": s.neg_inf_texels,
            "negative_texels": s.negative_texels,
            "solid_angle_weighted_mean": s.weighted_mean,
            "brightest": { "texel": [s.brightest_texel.0, s.brightest_texel.1],
                           "direction": s.brightest_direction, "value": s.brightest_value },
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    let ch = ["R", "G", "B"];
    writeln!(out, "file:      {}", path.display())?;
    writeln!(
        out,
        "size:      {} x {} (aspect {:.4})",
        probe.width,
        probe.height,
        f64::from(probe.width) / f64::from(probe.height)
    )?;
    writeln!(
        out,
        "channels:  {} ({})",
        probe.source_channels,
        if probe.source_channels == 4 {
            "RGBA, alpha ignored"
        } else {
            "RGB"
        }
    )?;
    for (c, name) in ch.iter().enumerate() {
        writeln!(
            out,
            "{name}:         min {:<14.6e} max {:<14.6e} mean {:.6e}",
            s.min[c], s.max[c], s.mean[c]
        )?;
    }
    writeln!(out, "NaN texels:        {}", s.nan_texels)?;
    writeln!(out, "+Inf texels:       {}", s.pos_inf_texels)?;
    writeln!(out, "-Inf texels:       {}", s.neg_inf_texels)?;
    writeln!(out, "negative texels:   {}", s.negative_texels)?;
    let m = s.weighted_mean;
    writeln!(
        out,
        "solid-angle-weighted mean radiance (negatives clamped to 0): {:.6e} {:.6e} {:.6e}",
        m[0], m[1], m[2]
    )?;
    let d = s.brightest_direction;
    let v = s.brightest_value;
    writeln!(
        out,
        "brightest texel:   ({}, {}) direction ({:+.5}, {:+.5}, {:+.5}) value {:.6e} {:.6e} {:.6e}",
        s.brightest_texel.0, s.brightest_texel.1, d[0], d[1], d[2], v[0], v[1], v[2]
    )?;
    Ok(())
}

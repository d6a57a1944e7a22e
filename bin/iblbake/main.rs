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
            let settings = BakeSettings {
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
            };
            check_output_folder(&output)?;
            let t = std::time::Instant::now();
            let mut equirect = iblbake::io::read_probe(&probe)?;
            let decode_s = t.elapsed().as_secs_f64();
            let probe_report = iblbake::bake::probe::prepare(&mut equirect, &probe, sanitize)?;
            let hash = iblbake::io::bake::sha256_file(&probe)?;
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
            let luts = |p: &LutPlan| {
                iblbake::io::lut_cache::load_or_build(cache.as_deref(), p, || {
                    iblbake::backend::cpu::brdf_lut::brdf_lut(p)
                })
            };
            let mut products =
                iblbake::bake::pipeline::compute(&equirect, &settings, &plan, &progress, &luts)?;
            if tty {
                eprintln!();
            }
            products
                .stage_seconds
                .insert(0, ("decode".into(), decode_s));
            if !output.is_dir() {
                std::fs::create_dir(&output).with_context(|| {
                    format!("{}: cannot create the output folder", output.display())
                })?;
            }
            let t = std::time::Instant::now();
            let (files, mut warnings) =
                iblbake::io::bake::write_bake(&output, &products, &settings, &plan, &hash)?;
            products
                .stage_seconds
                .push(("write".into(), t.elapsed().as_secs_f64()));
            if probe_report.negatives_clamped > 0 {
                warnings.push(format!(
                    "{}: {} negative channel values clamped to 0",
                    probe.display(),
                    probe_report.negatives_clamped
                ));
            }
            for w in &warnings {
                eprintln!("iblbake: warning: {w}");
            }
            if json {
                let v = serde_json::json!({
                    "probe": probe.display().to_string(),
                    "source_sha256": hash,
                    "settings": settings.describe(),
                    "files": files,
                    "stage_seconds": products.stage_seconds,
                    "probe_report": probe_report,
                    "warnings": warnings,
                });
                println!("{}", serde_json::to_string_pretty(&v)?);
            }
            Ok(())
        }
        Command::Lut {
            variant,
            size,
            output,
            format,
            zstd,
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
            let lut = iblbake::backend::cpu::brdf_lut::brdf_lut(&plan);
            let metadata = iblbake::bake::metadata::lut_metadata(&plan, format.name());
            iblbake::io::write_lut(&output, &lut, &metadata, format, zstd)
                .with_context(|| format!("writing the {variant} LUT"))?;
            Ok(())
        }
    }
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

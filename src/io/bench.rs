//! Running `iblbake bench`: the probe cases, the timed bakes (whole bakes as the CLI runs
//! them: decode to the last file written), the cached brute-force reference, and the
//! report: `raw.csv`, `summary.md`, `plot.png`, `plot.svg`.

use crate::bake::fast::{FastKnobs, Preset};
use crate::bake::pipeline::{BakeSettings, Output, OutputSet, Quality};
use crate::bake::plan::{RoughnessMapping, SpecularPlan};
use crate::bench::{self, Errors, ReferenceValues, SweepPoint};
use crate::io::atomic::write_atomic;
use crate::io::ktx2::KtxFormat;
use crate::texture::Equirect;
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The target case of the default preset: a 2048 x 1024 probe.
pub const TARGET_WIDTH: u32 = 2048;

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// The probes; each is benched as it is and, when narrower than 2048, nearest-
    /// upsampled to 2048 x 1024 (the same radiance function, so the same reference).
    pub probes: Vec<PathBuf>,
    /// The report folder.
    pub out: PathBuf,
    /// Timed runs per point (after one warm-up run).
    pub runs: usize,
    /// Presets only.
    pub quick: bool,
    /// Also the scaling series (face 128..1024, probe 512x256..8192x4096).
    pub scaling: bool,
    /// Another `iblbake` binary, timed side by side with this one as processes.
    pub baseline: Option<PathBuf>,
    /// This binary, for the process-timed rows.
    pub this_binary: Option<PathBuf>,
    /// Where upsampled probes, references, LUTs and scratch outputs are kept.
    pub cache_dir: PathBuf,
    /// For summary.md.
    pub command: String,
    /// For summary.md.
    pub commit: String,
    /// For summary.md.
    pub machine: String,
}

/// What a case is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseRole {
    /// Every sweep point.
    Sweep,
    /// The default preset at another face size.
    ScaleFace,
    /// The default preset at another probe size.
    ScaleProbe,
}

/// One probe file at one face size.
#[derive(Clone, Debug)]
pub struct Case {
    /// "blender_sunset@2048x1024", ...
    pub name: String,
    /// The file baked.
    pub file: PathBuf,
    /// The original probe (its reference is the case's).
    pub source: PathBuf,
    /// Probe size.
    pub width: u32,
    /// Probe size.
    pub height: u32,
    /// Specular face size.
    pub face: u32,
    /// What the case is for.
    pub role: CaseRole,
}

/// One measured (case, point).
#[derive(Clone, Debug)]
pub struct Row {
    /// The case.
    pub case: Case,
    /// "cpu" (in process), "cpu (process)" or "baseline (process)".
    pub backend: String,
    /// The sweep point.
    pub point: SweepPoint,
    /// Median seconds per stage (normalised names: decode, level0+pyramid, mip1.., irradiance,
    /// sh9, luts, write).
    pub stages: BTreeMap<String, f64>,
    /// Median wall seconds of the whole bake.
    pub total: f64,
    /// Every run's wall seconds.
    pub totals: Vec<f64>,
    /// Against the reference (not for baseline rows).
    pub errors: Option<Errors>,
}

/// The whole run.
#[derive(Clone, Debug)]
pub struct BenchReport {
    /// Every row.
    pub rows: Vec<Row>,
    /// Seconds to build the two LUTs without the cache (once per machine and version).
    pub lut_cold_seconds: f64,
}

fn default_settings(face: u32, quality: Quality) -> BakeSettings {
    BakeSettings {
        face_size: face,
        min_face: 16,
        irradiance_size: 32,
        mapping: RoughnessMapping::Linear,
        format: KtxFormat::Rgba16f,
        outputs: OutputSet(Output::ALL.into_iter().collect()),
        quality,
        sanitize: false,
        backend: "cpu".into(),
    }
}

/// The stage's column name.
fn stage_key(name: &str) -> Option<String> {
    if name.starts_with("level 0 and source pyramid") {
        return Some("level0+pyramid".into());
    }
    if let Some(rest) = name.strip_prefix("specular level ") {
        let m: String = rest.chars().take_while(char::is_ascii_digit).collect();
        return Some(format!("mip{m}"));
    }
    if name.starts_with("lut ") {
        return Some("luts".into());
    }
    Some(name.to_string())
}

fn stage_map(stages: &[(String, f64)]) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    for (name, s) in stages {
        if let Some(k) = stage_key(name) {
            *m.entry(k).or_insert(0.0) += s;
        }
    }
    m
}

fn medians(runs: &[BTreeMap<String, f64>]) -> BTreeMap<String, f64> {
    let mut keys: Vec<&String> = runs.iter().flat_map(|r| r.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|k| {
            let v: Vec<f64> = runs.iter().filter_map(|r| r.get(k).copied()).collect();
            (k.clone(), bench::median(&v))
        })
        .collect()
}

fn file_stem(p: &Path) -> String {
    p.file_stem()
        .map_or_else(|| "probe".into(), |s| s.to_string_lossy().into_owned())
}

/// `probe` nearest-upsampled by `factor` (each texel becomes factor x factor equal
/// texels: the same piecewise-constant radiance), written once into `dir` as f32 EXR.
fn upsampled(src: &Path, probe: &Equirect, factor: u32, dir: &Path) -> Result<PathBuf> {
    let hash = crate::io::bake::sha256_file(src)?;
    let path = dir.join(format!("{}-{}-x{factor}.exr", file_stem(src), &hash[..12]));
    if path.is_file() {
        return Ok(path);
    }
    let (w, h) = (probe.width * factor, probe.height * factor);
    let texels = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w / factor, k / w / factor);
            probe.texels[(y * probe.width + x) as usize]
        })
        .collect();
    let up = Equirect {
        width: w,
        height: h,
        source_channels: 3,
        texels,
    };
    write_atomic(&path, &crate::io::exr::encode_rgb(&up)?)?;
    Ok(path)
}

/// The reference of `source` for a face size, from the cache or computed and stored.
fn reference(source: &Path, face: u32, dir: &Path, log: &dyn Fn(&str)) -> Result<ReferenceValues> {
    let hash = crate::io::bake::sha256_file(source)?;
    let path = dir.join(format!(
        "reference-v{}-{}-{face}.json",
        bench::REFERENCE_VERSION,
        &hash[..16]
    ));
    if let Ok(bytes) = std::fs::read(&path) {
        if let Ok(v) = serde_json::from_slice::<ReferenceValues>(&bytes) {
            return Ok(v);
        }
    }
    log(&format!(
        "computing the brute-force reference of {} for a {face} cube (cached in {})",
        source.display(),
        dir.display()
    ));
    let mut probe = crate::io::read_probe(source)?;
    crate::bake::probe::prepare(&mut probe, source, false)?;
    let settings = default_settings(face, Quality::Reference);
    let plan = SpecularPlan::new(face, settings.min_face, settings.mapping)?;
    let v = bench::reference_values(&probe, &plan, settings.irradiance_size);
    let text = serde_json::to_vec(&v).map_err(|e| Error::encode("JSON", e.to_string()))?;
    write_atomic(&path, &text)?;
    Ok(v)
}

/// The cases of a config.
///
/// # Errors
/// If a probe cannot be read or an upsampled copy cannot be written.
pub fn cases(cfg: &BenchConfig) -> Result<Vec<Case>> {
    let mut out = Vec::new();
    let mut smallest: Option<(PathBuf, Equirect)> = None;
    for p in &cfg.probes {
        let probe = crate::io::read_probe(p)?;
        let name = file_stem(p);
        let case = |name: String, file: PathBuf, factor: u32, face: u32, role| Case {
            name,
            file,
            source: p.clone(),
            width: probe.width * factor,
            height: probe.height * factor,
            face,
            role,
        };
        out.push(case(name.clone(), p.clone(), 1, 256, CaseRole::Sweep));
        if probe.width < TARGET_WIDTH && TARGET_WIDTH.is_multiple_of(probe.width) {
            let factor = TARGET_WIDTH / probe.width;
            let file = upsampled(p, &probe, factor, &cfg.cache_dir)?;
            let target = format!("{name}@{}x{}", TARGET_WIDTH, TARGET_WIDTH / 2);
            out.push(case(
                target.clone(),
                file.clone(),
                factor,
                256,
                CaseRole::Sweep,
            ));
            if cfg.scaling && out.iter().filter(|c| c.role == CaseRole::ScaleFace).count() == 0 {
                for face in [128, 512, 1024] {
                    out.push(case(
                        target.clone(),
                        file.clone(),
                        factor,
                        face,
                        CaseRole::ScaleFace,
                    ));
                }
            }
        }
        if smallest.as_ref().is_none_or(|(_, s)| probe.width < s.width) {
            smallest = Some((p.clone(), probe));
        }
    }
    if cfg.scaling {
        if let Some((p, probe)) = smallest {
            let mut factor = 1;
            while probe.width * factor <= 8192 {
                let (w, h) = (probe.width * factor, probe.height * factor);
                let file = if factor == 1 {
                    p.clone()
                } else {
                    upsampled(&p, &probe, factor, &cfg.cache_dir)?
                };
                out.push(Case {
                    name: format!("{}@{w}x{h}", file_stem(&p)),
                    file,
                    source: p.clone(),
                    width: w,
                    height: h,
                    face: 256,
                    role: CaseRole::ScaleProbe,
                });
                factor *= 2;
            }
        }
    }
    Ok(out)
}

/// Runs the bench; `log` hears one line per point.
///
/// # Errors
/// Any bake's error, or the report's folder not being writable.
pub fn run(
    cfg: &BenchConfig,
    gpu: Option<&crate::backend::gpu::GpuContext>,
    log: &dyn Fn(&str),
) -> Result<BenchReport> {
    std::fs::create_dir_all(&cfg.cache_dir).map_err(|e| Error::io(&cfg.cache_dir, e))?;
    let scratch = cfg.cache_dir.join("bench-out");
    let lut_dir = cfg.cache_dir.join("luts");
    let t = Instant::now();
    for variant in [
        crate::bake::lut::LutVariant::Schlick,
        crate::bake::lut::LutVariant::Smith,
    ] {
        let plan = crate::bake::lut::LutPlan::new(
            crate::bake::lut::DEFAULT_SIZE,
            crate::bake::lut::DEFAULT_SIZE,
            variant,
        )?;
        let _ = crate::backend::cpu::brdf_lut::brdf_lut(&plan);
    }
    let lut_cold_seconds = t.elapsed().as_secs_f64();
    let cases = cases(cfg)?;
    let points = bench::sweep(cfg.quick);
    let default_point = points
        .iter()
        .find(|p| p.preset == Some(Preset::Default))
        .cloned()
        .ok_or_else(|| Error::invalid("bench", "sweep", "has no default point"))?;
    let mut rows = Vec::new();
    for case in &cases {
        let want = reference(&case.source, case.face, &cfg.cache_dir, log)?;
        let pts: Vec<&SweepPoint> = if case.role == CaseRole::Sweep {
            points.iter().collect()
        } else {
            vec![&default_point]
        };
        // The GPU (when one opened) runs the default preset on the 2048x1024 cases.
        let mut jobs: Vec<(&SweepPoint, Option<&crate::backend::gpu::GpuContext>)> =
            pts.iter().map(|p| (*p, None)).collect();
        if let Some(ctx) = gpu {
            if case.role == CaseRole::Sweep && case.width == TARGET_WIDTH {
                jobs.push((&default_point, Some(ctx)));
            }
        }
        for (point, on_gpu) in jobs {
            let quality = match point.preset {
                Some(p) => Quality::Fast(p),
                None => Quality::Custom(point.knobs),
            };
            let mut settings = default_settings(case.face, quality);
            if let Some(ctx) = on_gpu {
                settings.backend = format!("gpu: {}", ctx.adapter);
            }
            let plan = SpecularPlan::new(case.face, settings.min_face, settings.mapping)?;
            let mut stage_runs = Vec::new();
            let mut totals = Vec::new();
            let mut errors = None;
            for k in 0..=cfg.runs {
                let t = Instant::now();
                let run = crate::io::bake::run_bake(
                    &case.file,
                    &scratch,
                    &settings,
                    &plan,
                    Some(&lut_dir),
                    &|_| {},
                    on_gpu,
                )?;
                let wall = t.elapsed().as_secs_f64();
                if k == 0 {
                    errors = Some(bench::errors(&run.products, &want));
                    continue; // warm-up
                }
                stage_runs.push(stage_map(&run.products.stage_seconds));
                totals.push(wall);
            }
            let row = Row {
                case: case.clone(),
                backend: on_gpu
                    .map_or_else(|| "cpu".into(), |c| format!("gpu ({})", c.adapter.name)),
                point: point.clone(),
                stages: medians(&stage_runs),
                total: bench::median(&totals),
                totals,
                errors,
            };
            log(&format!(
                "{} face {} {} on {}: {:.3} s, worst specular rel-RMSE {:.3} %",
                case.name,
                case.face,
                point.name,
                row.backend,
                row.total,
                100.0 * row.errors.as_ref().map_or(f64::NAN, Errors::worst_specular)
            ));
            rows.push(row);
        }
        if case.role == CaseRole::Sweep {
            for (label, bin) in [
                ("cpu (process)", &cfg.this_binary),
                ("baseline (process)", &cfg.baseline),
            ] {
                let (Some(bin), Some(_)) = (bin, &cfg.baseline) else {
                    continue;
                };
                let row = process_row(bin, label, case, &default_point, cfg.runs, &scratch)?;
                log(&format!("{} {label}: {:.3} s", case.name, row.total));
                rows.push(row);
            }
        }
    }
    Ok(BenchReport {
        rows,
        lut_cold_seconds,
    })
}

/// Times `bin bake` as a process (its own `--json` stage times), for side-by-side
/// comparisons with another build.
fn process_row(
    bin: &Path,
    label: &str,
    case: &Case,
    point: &SweepPoint,
    runs: usize,
    scratch: &Path,
) -> Result<Row> {
    let mut stage_runs = Vec::new();
    let mut totals = Vec::new();
    for k in 0..=runs {
        let t = Instant::now();
        let out = std::process::Command::new(bin)
            .arg("bake")
            .arg(&case.file)
            .arg("-o")
            .arg(scratch)
            .args(["--json", "--size", &case.face.to_string()])
            .output()
            .map_err(|e| Error::io(bin, e))?;
        let wall = t.elapsed().as_secs_f64();
        if !out.status.success() {
            return Err(Error::invalid(
                "--baseline",
                bin.display().to_string(),
                format!(
                    "bake failed: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
            ));
        }
        if k == 0 {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&out.stdout)
            .map_err(|e| Error::invalid("--baseline", bin.display().to_string(), e.to_string()))?;
        let stages: Vec<(String, f64)> = v["stage_seconds"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|s| Some((s[0].as_str()?.to_string(), s[1].as_f64()?)))
                    .collect()
            })
            .unwrap_or_default();
        stage_runs.push(stage_map(&stages));
        totals.push(wall);
    }
    Ok(Row {
        case: case.clone(),
        backend: label.into(),
        point: point.clone(),
        stages: medians(&stage_runs),
        total: bench::median(&totals),
        totals,
        errors: None,
    })
}

fn knob_cols(k: &FastKnobs) -> String {
    format!(
        "{},{},{},{},{},{},{}",
        k.per_lobe, k.cone_lobes, k.far_ratio, k.sun_ratio, k.min_near_ratio, k.segments, k.density
    )
}

const MAX_MIPS: usize = 7;
const STAGE_COLS: [&str; 12] = [
    "decode",
    "level0+pyramid",
    "mip1",
    "mip2",
    "mip3",
    "mip4",
    "mip5",
    "mip6",
    "irradiance",
    "sh9",
    "luts",
    "write",
];

/// raw.csv: one row per (case, backend, point); times in seconds, errors as fractions.
#[must_use]
pub fn csv(report: &BenchReport) -> String {
    let mut s = String::from(
        "case,width,height,face,backend,point,preset,per_lobe,cone_lobes,far_ratio,sun_ratio,min_near_ratio,segments,density,runs,total_s",
    );
    for c in STAGE_COLS {
        let _ = write!(s, ",{c}_s");
    }
    for m in 0..MAX_MIPS {
        let _ = write!(s, ",mip{m}_rel_rmse,mip{m}_p99");
    }
    s.push_str(
        ",irradiance_rel_rmse,irradiance_p99,sh9_rel,worst_specular_rel_rmse,all_totals_s\n",
    );
    let f = |v: Option<f64>| {
        v.filter(|v| v.is_finite())
            .map_or(String::new(), |v| format!("{v:.6e}"))
    };
    for r in &report.rows {
        let c = &r.case;
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{:.4}",
            c.name,
            c.width,
            c.height,
            c.face,
            r.backend,
            r.point.name,
            r.point.preset.map_or("", Preset::name),
            knob_cols(&r.point.knobs),
            r.totals.len(),
            r.total
        );
        for col in STAGE_COLS {
            let _ = write!(
                s,
                ",{}",
                r.stages
                    .get(col)
                    .map_or(String::new(), |v| format!("{v:.4}"))
            );
        }
        let e = r.errors.as_ref();
        for m in 0..MAX_MIPS {
            let sm = e.and_then(|e| e.specular.get(m));
            let _ = write!(
                s,
                ",{},{}",
                f(sm.map(|x| x.rel_rmse)),
                f(sm.map(|x| x.p99_rel))
            );
        }
        let _ = writeln!(
            s,
            ",{},{},{},{},{}",
            f(e.map(|e| e.irradiance.rel_rmse)),
            f(e.map(|e| e.irradiance.p99_rel)),
            f(e.map(|e| e.sh9_rel)),
            f(e.map(Errors::worst_specular)),
            r.totals
                .iter()
                .map(|t| format!("{t:.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    s
}

/// One point of the target plot: mean over the 2048 x 1024 cases of the median wall
/// time, and the worst specular rel-RMSE over those cases and every mip.
#[derive(Clone, Debug)]
pub struct FrontPoint {
    /// The sweep point.
    pub point: SweepPoint,
    /// Seconds.
    pub time: f64,
    /// Fraction.
    pub error: f64,
}

/// The target plot's points, and which are on the front.
#[must_use]
pub fn target_points(report: &BenchReport) -> (Vec<FrontPoint>, Vec<usize>) {
    let mut pts: Vec<FrontPoint> = Vec::new();
    let target: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| {
            r.case.role == CaseRole::Sweep && r.case.width == TARGET_WIDTH && r.backend == "cpu"
        })
        .collect();
    let mut names: Vec<&SweepPoint> = target.iter().map(|r| &r.point).collect();
    names.dedup_by(|a, b| a.name == b.name);
    for p in names {
        let rows: Vec<&&Row> = target.iter().filter(|r| r.point.name == p.name).collect();
        let time = rows.iter().map(|r| r.total).sum::<f64>() / rows.len() as f64;
        let error = rows
            .iter()
            .filter_map(|r| r.errors.as_ref().map(Errors::worst_specular))
            .fold(0.0, f64::max);
        if !pts.iter().any(|q| q.point.name == p.name) {
            pts.push(FrontPoint {
                point: p.clone(),
                time,
                error,
            });
        }
    }
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.time, p.error)).collect();
    let front = bench::pareto_front(&xy);
    (pts, front)
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.3} %", 100.0 * v)
    } else {
        "-".into()
    }
}

/// A stage's median in a summary table ("-" when the row has no such stage).
fn stage_cell(r: &Row, key: &str) -> String {
    r.stages.get(key).map_or("-".into(), |v| format!("{v:.3}"))
}

/// summary.md.
#[must_use]
pub fn summary(cfg: &BenchConfig, report: &BenchReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# iblbake bench: {}\n",
        cfg.out
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    );
    let _ = writeln!(s, "- machine: {}", cfg.machine);
    let _ = writeln!(s, "- commit: {}", cfg.commit);
    let _ = writeln!(s, "- command: `{}`", cfg.command);
    let _ = writeln!(
        s,
        "- each point: 1 warm-up + {} timed runs of the whole bake as `iblbake bake` runs it (decode, 256 specular cube with 5 mips, 32 irradiance, SH9, the two 128x128 LUTs from the cache, glTF/X3D manifests, every file written); medians. Errors: rel-RMSE and p99 against the brute-force reference at a {g}x{g} texel grid per face of every mip (level 0 against the area resample with 16 chords per texel edge).",
        cfg.runs,
        g = bench::GRID
    );
    let _ = writeln!(
        s,
        "- building the two LUTs without the cache (the first bake on a machine): {:.2} s\n",
        report.lut_cold_seconds
    );
    let (pts, front) = target_points(report);
    let _ = writeln!(
        s,
        "## Error against time, 2048x1024 probes (plot.png, plot.svg)\n"
    );
    let _ = writeln!(s, "Time: mean over the 2048x1024 probes of the median wall time. Error: worst specular rel-RMSE over those probes and every mip.\n");
    let _ = writeln!(
        s,
        "| point | knobs | time | worst specular rel-RMSE | on the front |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (k, p) in pts.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {}{} | {} | {:.3} s | {} | {} |",
            p.point.name,
            if p.point.preset.is_some() {
                " (preset)"
            } else {
                ""
            },
            p.point.knobs,
            p.time,
            pct(p.error),
            if front.contains(&k) { "yes" } else { "" }
        );
    }
    let _ = writeln!(s, "\n## Presets, every probe\n");
    let _ = writeln!(s, "| case | preset | total | decode | level0+pyramid | mip1 | mip2 | mip3 | mip4 | irradiance | sh9 | luts | write | specular rel-RMSE per mip (0..4) | worst p99 | irradiance rel-RMSE | SH9 |");
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in report.rows.iter().filter(|r| {
        r.point.preset.is_some() && r.case.role == CaseRole::Sweep && r.backend == "cpu"
    }) {
        let e = r.errors.as_ref();
        let st = |k: &str| stage_cell(r, k);
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} s | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.case.name,
            r.point.name,
            r.total,
            st("decode"),
            st("level0+pyramid"),
            st("mip1"),
            st("mip2"),
            st("mip3"),
            st("mip4"),
            st("irradiance"),
            st("sh9"),
            st("luts"),
            st("write"),
            e.map_or("-".into(), |e| e
                .specular
                .iter()
                .map(|m| format!("{:.3}", 100.0 * m.rel_rmse))
                .collect::<Vec<_>>()
                .join(" / ")
                + " %"),
            pct(e.map_or(f64::NAN, |e| e.specular.iter().map(|m| m.p99_rel).fold(0.0, f64::max))),
            pct(e.map_or(f64::NAN, |e| e.irradiance.rel_rmse)),
            e.map_or("-".into(), |e| format!("{:.1e}", e.sh9_rel)),
        );
    }
    let scaling: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| {
            r.case.role != CaseRole::Sweep
                || (r.point.preset == Some(Preset::Default) && r.backend == "cpu")
        })
        .collect();
    // The face series' probe: its 256 row is the sweep's default on the same probe.
    let face_source = report
        .rows
        .iter()
        .find(|x| x.case.role == CaseRole::ScaleFace)
        .map(|x| &x.case.source);
    if report.rows.iter().any(|r| r.case.role != CaseRole::Sweep) {
        let _ = writeln!(s, "\n## Scaling, default preset\n");
        for (title, role, key) in [
            ("Face size (probe 2048x1024)", CaseRole::ScaleFace, "face"),
            ("Probe size (face 256)", CaseRole::ScaleProbe, "probe"),
        ] {
            let _ = writeln!(s, "{title}:\n");
            let _ = writeln!(s, "| {key} | total | decode | level0+pyramid | mip1 | rest | worst specular rel-RMSE |");
            let _ = writeln!(s, "|---|---|---|---|---|---|---|");
            let mut rows: Vec<&&Row> = scaling
                .iter()
                .filter(|r| {
                    r.case.role == role
                        || (role == CaseRole::ScaleFace
                            && r.case.role == CaseRole::Sweep
                            && r.case.width == TARGET_WIDTH
                            && Some(&r.case.source) == face_source)
                })
                .collect();
            rows.sort_by_key(|r| (r.case.face, r.case.width));
            for r in rows {
                let g = |k: &str| r.stages.get(k).copied().unwrap_or(0.0);
                let rest = r.total - g("decode") - g("level0+pyramid") - g("mip1");
                let _ = writeln!(
                    s,
                    "| {} | {:.3} s | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
                    if role == CaseRole::ScaleFace {
                        r.case.face.to_string()
                    } else {
                        format!("{}x{}", r.case.width, r.case.height)
                    },
                    r.total,
                    g("decode"),
                    g("level0+pyramid"),
                    g("mip1"),
                    rest,
                    pct(r.errors.as_ref().map_or(f64::NAN, Errors::worst_specular))
                );
            }
            s.push('\n');
        }
    }
    let gpus: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.backend.starts_with("gpu"))
        .collect();
    if !gpus.is_empty() {
        let _ = writeln!(s, "\n## Backends side by side, default preset\n");
        let _ = writeln!(s, "Level 0, the source pyramid and the LUTs (from the cache) run on the CPU for both; the GPU computes the specular mips >= 1, the irradiance and SH9.\n");
        let _ = writeln!(s, "| case | backend | total | level0+pyramid | mip1 | mip2 | mip3 | mip4 | irradiance | worst specular rel-RMSE |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for g in gpus {
            let cpu = report.rows.iter().find(|r| {
                r.backend == "cpu"
                    && r.case.name == g.case.name
                    && r.case.face == g.case.face
                    && r.point.name == g.point.name
            });
            for r in cpu.into_iter().chain([g]) {
                let st = |k: &str| stage_cell(r, k);
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.3} s | {} | {} | {} | {} | {} | {} | {} |",
                    r.case.name,
                    r.backend,
                    r.total,
                    st("level0+pyramid"),
                    st("mip1"),
                    st("mip2"),
                    st("mip3"),
                    st("mip4"),
                    st("irradiance"),
                    pct(r.errors.as_ref().map_or(f64::NAN, Errors::worst_specular))
                );
            }
        }
    }
    let procs: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.backend.ends_with("(process)"))
        .collect();
    if !procs.is_empty() {
        let _ = writeln!(s, "\n## This build against the baseline binary, side by side (processes, default settings)\n");
        let _ = writeln!(s, "| case | binary | total | decode | level0+pyramid | mip1 | mip2 | irradiance | write |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for r in procs {
            let st = |k: &str| stage_cell(r, k);
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} s | {} | {} | {} | {} | {} | {} |",
                r.case.name,
                r.backend,
                r.total,
                st("decode"),
                st("level0+pyramid"),
                st("mip1"),
                st("mip2"),
                st("irradiance"),
                st("write")
            );
        }
    }
    s
}

/// Writes raw.csv, summary.md, plot.png and plot.svg into `cfg.out`.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_report(cfg: &BenchConfig, report: &BenchReport) -> Result<()> {
    std::fs::create_dir_all(&cfg.out).map_err(|e| Error::io(&cfg.out, e))?;
    write_atomic(&cfg.out.join("raw.csv"), csv(report).as_bytes())?;
    write_atomic(&cfg.out.join("summary.md"), summary(cfg, report).as_bytes())?;
    let (pts, front) = target_points(report);
    let plot: Vec<crate::io::plot::PlotPoint> = pts
        .iter()
        .enumerate()
        .map(|(k, p)| crate::io::plot::PlotPoint {
            label: p.point.name.clone(),
            time: p.time,
            error: p.error,
            on_front: front.contains(&k),
            preset: p.point.preset.is_some(),
        })
        .collect();
    let machine = cfg.machine.split(' ').next().unwrap_or_default();
    let title = format!("iblbake: whole bake of 2048x1024 probes, 256 cube ({machine})");
    let (png, svg) = crate::io::plot::render(&plot, &title)?;
    write_atomic(&cfg.out.join("plot.png"), &png)?;
    write_atomic(&cfg.out.join("plot.svg"), svg.as_bytes())?;
    Ok(())
}

//! The bench's report: raw.csv, summary.md and the target plot.

use crate::bench::cases::{BenchConfig, CaseRole, TARGET_WIDTH};
use crate::bench::run::{BenchReport, Row};
use crate::bench::sweep::{self, Errors, SweepPoint};
use crate::io::atomic::write_atomic;
use crate::plan::fast::{FastKnobs, Preset};
use crate::{Error, Result};
use std::fmt::Write as _;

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
        ",irradiance_rel_rmse,irradiance_p99,sh9_rel,worst_specular_rel_rmse,worst_bright_rel_rmse,mip0_bright_rel_rmse,all_totals_s\n",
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
            ",{},{},{},{},{},{},{}",
            f(e.map(|e| e.irradiance.rel_rmse)),
            f(e.map(|e| e.irradiance.p99_rel)),
            f(e.map(|e| e.sh9_rel)),
            f(e.map(Errors::worst_specular)),
            f(e.map(Errors::worst_bright)),
            f(e.and_then(|e| e.bright.first().copied().flatten().map(|b| b.rel_rmse))),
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
            // The worst texels count: the grid's error or the bright stratum's.
            .filter_map(|r| {
                r.errors
                    .as_ref()
                    .map(|e| e.worst_specular().max(e.worst_bright()))
            })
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
    let front = sweep::pareto_front(&xy);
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

/// The CPU default rows of one scaling series, smallest first: the face series also
/// takes the sweep's default on its probe (its face-256 point).
fn scaling_rows(report: &BenchReport, role: CaseRole) -> Vec<&Row> {
    let face_source = report
        .rows
        .iter()
        .find(|x| x.case.role == CaseRole::ScaleFace)
        .map(|x| &x.case.source);
    let mut rows: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.backend == "cpu")
        .filter(|r| {
            r.case.role == role
                || (role == CaseRole::ScaleFace
                    && r.case.role == CaseRole::Sweep
                    && r.point.preset == Some(Preset::Default)
                    && r.case.width == TARGET_WIDTH
                    && Some(&r.case.source) == face_source)
        })
        .collect();
    rows.sort_by_key(|r| (r.case.face, r.case.width));
    rows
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
        "- each point: 1 warm-up + {} timed runs of the whole bake as `iblbake bake` runs it (decode, 256 specular cube with 5 mips, 32 irradiance, SH9, the two 128x128 LUTs from the cache, glTF/X3D manifests, every file written); medians. Errors: rel-RMSE and p99 against the brute-force reference at a {g}x{g} texel grid per face of every mip (level 0 against the area resample with 16 chords per texel edge), and separately on each mip's bright stratum: every texel whose lobe (3 lobe radii; two texels for level 0) reaches a texel above the sparse threshold, at most 1500 per mip, where a regular grid rarely lands.",
        cfg.runs,
        g = sweep::GRID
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
    let _ = writeln!(s, "| case | preset | total | decode | level0+pyramid | mip1 | mip2 | mip3 | mip4 | irradiance | sh9 | luts | write | specular rel-RMSE per mip (0..4) | bright stratum per mip (0..4) | worst p99 | irradiance rel-RMSE | SH9 |");
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in report.rows.iter().filter(|r| {
        r.point.preset.is_some() && r.case.role == CaseRole::Sweep && r.backend == "cpu"
    }) {
        let e = r.errors.as_ref();
        let st = |k: &str| stage_cell(r, k);
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} s | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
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
            e.map_or("-".into(), |e| e
                .bright
                .iter()
                .map(|m| m.map_or("-".into(), |m| format!("{:.3}", 100.0 * m.rel_rmse)))
                .collect::<Vec<_>>()
                .join(" / ")
                + " %"),
            pct(e.map_or(f64::NAN, |e| e.specular.iter().map(|m| m.p99_rel).fold(0.0, f64::max))),
            pct(e.map_or(f64::NAN, |e| e.irradiance.rel_rmse)),
            e.map_or("-".into(), |e| format!("{:.1e}", e.sh9_rel)),
        );
    }
    if report.rows.iter().any(|r| r.case.role != CaseRole::Sweep) {
        let _ = writeln!(
            s,
            "\n## Scaling, default preset (scaling.png, scaling.svg: log-log)\n"
        );
        for (title, role, key) in [
            ("Face size (probe 2048x1024)", CaseRole::ScaleFace, "face"),
            ("Probe size (face 256)", CaseRole::ScaleProbe, "probe"),
        ] {
            let _ = writeln!(s, "{title}:\n");
            let _ = writeln!(s, "| {key} | total | decode | level0+pyramid | mip1 | rest | worst specular rel-RMSE |");
            let _ = writeln!(s, "|---|---|---|---|---|---|---|");
            let rows = scaling_rows(report, role);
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
    let plot: Vec<crate::bench::plot::PlotPoint> = pts
        .iter()
        .enumerate()
        .map(|(k, p)| crate::bench::plot::PlotPoint {
            label: p.point.name.clone(),
            time: p.time,
            error: p.error,
            on_front: front.contains(&k),
            preset: p.point.preset.is_some(),
        })
        .collect();
    let machine = cfg.machine.split(' ').next().unwrap_or_default();
    let title = format!("iblbake: whole bake of 2048x1024 probes, 256 cube ({machine})");
    let (png, svg) = crate::bench::plot::render(&plot, &title)?;
    write_atomic(&cfg.out.join("plot.png"), &png)?;
    write_atomic(&cfg.out.join("plot.svg"), svg.as_bytes())?;
    if report.rows.iter().any(|r| r.case.role != CaseRole::Sweep) {
        let series = |name: &str, role, texels: fn(&Row) -> f64| crate::bench::plot::Series {
            name: name.into(),
            points: scaling_rows(report, role)
                .iter()
                .map(|r| (texels(r), r.total))
                .collect(),
        };
        let (png, svg) = crate::bench::plot::render_scaling(
            &[
                series(
                    "face 64..2048 (2048x1024 probe): cube texels",
                    CaseRole::ScaleFace,
                    |r| 6.0 * f64::from(r.case.face).powi(2),
                ),
                series(
                    "probe 1024x512..8192x4096 (face 256): probe texels",
                    CaseRole::ScaleProbe,
                    |r| f64::from(r.case.width) * f64::from(r.case.height),
                ),
            ],
            &format!("iblbake: whole default bake against size ({machine})"),
        )?;
        write_atomic(&cfg.out.join("scaling.png"), &png)?;
        write_atomic(&cfg.out.join("scaling.svg"), svg.as_bytes())?;
    }
    Ok(())
}

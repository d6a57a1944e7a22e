//! The stages of a bake as values: what the progress line shows, what `--json` times
//! and what the bench's columns sum, without parsing text back.

use crate::backend::Backend;
use crate::plan::settings::{BakeSettings, Output, Quality};
use crate::texture::LutVariant;
use std::time::Instant;

/// One stage of a bake, in the order it runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Reading, decoding and hashing the probe, and checking it against the contract.
    Decode,
    /// The fast path's level 0 and source pyramid (with the sparse set's size).
    Level0AndSource {
        /// Texels in the sparse bright set.
        sparse: usize,
    },
    /// Uploading the sources to the GPU.
    Upload,
    /// Specular mip `level` (perceptual roughness `r`); level 0 is the box resample.
    Specular {
        /// The mip.
        level: usize,
        /// Its perceptual roughness.
        r: f64,
    },
    /// Charlie (sheen) mip `level` (sheen roughness `r`).
    Charlie {
        /// The mip.
        level: usize,
        /// Its sheen roughness.
        r: f64,
    },
    /// The irradiance cube.
    Irradiance,
    /// SH9.
    Sh9,
    /// One LUT.
    Lut(LutVariant),
    /// Writing the output set.
    Write,
}

impl Stage {
    /// The bench's column: decode, level0+pyramid, gpu upload, mip0.., irradiance, sh9,
    /// luts (every LUT together), write.
    #[must_use]
    pub fn key(&self) -> String {
        match self {
            Stage::Decode => "decode".into(),
            Stage::Level0AndSource { .. } => "level0+pyramid".into(),
            Stage::Upload => "gpu upload".into(),
            Stage::Specular { level, .. } => format!("mip{level}"),
            Stage::Charlie { level, .. } => format!("charlie{level}"),
            Stage::Irradiance => "irradiance".into(),
            Stage::Sh9 => "sh9".into(),
            Stage::Lut(_) => "luts".into(),
            Stage::Write => "write".into(),
        }
    }

    /// The column of a stage named as `--json` names it (for another build's output,
    /// timed as a process by the bench: the only place names are read back).
    #[must_use]
    pub fn key_of_name(name: &str) -> String {
        if name.starts_with("level 0 and source pyramid") {
            return "level0+pyramid".into();
        }
        if let Some(rest) = name.strip_prefix("charlie level ") {
            let m: String = rest.chars().take_while(char::is_ascii_digit).collect();
            return format!("charlie{m}");
        }
        if let Some(rest) = name.strip_prefix("specular level ") {
            let m: String = rest.chars().take_while(char::is_ascii_digit).collect();
            return format!("mip{m}");
        }
        if name.starts_with("lut ") {
            return "luts".into();
        }
        name.to_string()
    }

    /// Every stage a bake with `settings` on `backend` reports, in order.
    #[must_use]
    pub fn planned(settings: &BakeSettings, backend: &Backend) -> Vec<Stage> {
        let o = &settings.outputs;
        let mut v = vec![Stage::Decode];
        if settings.fast.is_some() && settings.quality != Quality::Reference {
            v.push(Stage::Level0AndSource { sparse: 0 });
            if backend.uploads() {
                v.push(Stage::Upload);
            }
        }
        if o.has(Output::Specular) {
            for (m, l) in settings.plan.levels.iter().enumerate() {
                v.push(Stage::Specular {
                    level: m,
                    r: l.perceptual_roughness,
                });
            }
        }
        if o.has(Output::Charlie) {
            for (m, l) in settings.plan.levels.iter().enumerate() {
                v.push(Stage::Charlie {
                    level: m,
                    r: l.perceptual_roughness,
                });
            }
        }
        if o.has(Output::Irradiance) {
            v.push(Stage::Irradiance);
        }
        if settings.needs_sh9() {
            v.push(Stage::Sh9);
        }
        v.extend(settings.luts.iter().map(|l| Stage::Lut(l.variant)));
        v.extend(settings.charlie_lut.iter().map(|l| Stage::Lut(l.variant)));
        v.push(Stage::Write);
        v
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Decode => f.write_str("decode"),
            Stage::Level0AndSource { sparse } => write!(
                f,
                "level 0 and source pyramid ({sparse} sparse bright texels)"
            ),
            Stage::Upload => f.write_str("gpu upload"),
            Stage::Specular { level: 0, .. } => f.write_str("specular level 0 (area resample)"),
            Stage::Specular { level, r } => write!(f, "specular level {level} (r = {r:.3})"),
            Stage::Charlie { level, r } => write!(f, "charlie level {level} (r = {r:.3})"),
            Stage::Irradiance => f.write_str("irradiance"),
            Stage::Sh9 => f.write_str("sh9"),
            Stage::Lut(v) => write!(f, "lut {v}"),
            Stage::Write => f.write_str("write"),
        }
    }
}

/// Progress as the bake reports it after each stage.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// The stage just finished.
    pub stage: Stage,
    /// Stages finished so far (never above `total`).
    pub done: usize,
    /// Stages of the whole bake.
    pub total: usize,
}

/// Times the stages of one bake and reports each as it completes.
pub struct StageClock<'a> {
    last: Instant,
    total: usize,
    /// (stage, seconds), in order.
    pub stages: Vec<(Stage, f64)>,
    report: &'a dyn Fn(Progress),
}

impl<'a> StageClock<'a> {
    /// A clock for a bake of `total` stages, starting now.
    #[must_use]
    pub fn new(total: usize, report: &'a dyn Fn(Progress)) -> Self {
        StageClock {
            last: Instant::now(),
            total,
            stages: Vec::new(),
            report,
        }
    }

    /// Records `stage` as finished: its time is the time since the previous one.
    pub fn done(&mut self, stage: Stage) {
        let now = Instant::now();
        self.stages
            .push((stage, now.duration_since(self.last).as_secs_f64()));
        self.last = now;
        let done = self.stages.len();
        (self.report)(Progress {
            stage,
            done: done.min(self.total),
            total: self.total.max(done),
        });
    }

    /// Restarts the current stage's time (work between stages that is not a stage).
    pub fn restart(&mut self) {
        self.last = Instant::now();
    }
}

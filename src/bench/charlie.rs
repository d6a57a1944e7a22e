//! The bench's Charlie section: the sheen cube baked at several faces, each mip's time
//! beside its error against an independent brute force (f64): mips >= 1 summed over
//! every probe texel with the normalised kernel (`plan::charlie::kernel`) at its
//! centre; mip 0 (the limit r -> 0+) the great circle perpendicular to R walked exactly
//! through the level-0 reference's texel grid ([`exact_ring`]). The reference is taken
//! at a seeded random draw of texels and at the brightest 1 % of the mip (where a sun's
//! lobe or ring lands), so a face of 512 is checked in seconds.

use crate::backend::Backend;
use crate::bake::compute::compute;
use crate::bake::stage::{Progress, Stage, StageClock};
use crate::compare::{sampled_error, CubeError};
use crate::math::direction::{direction_to_cube_texel, equirect_texel_direction, CubeFace};
use crate::math::sequence::SplitMix64;
use crate::math::solid_angle::equirect_texel_solid_angle;
use crate::plan::charlie::kernel;
use crate::plan::fast::Preset;
use crate::plan::settings::{BakeOptions, BakeSettings, Output, Quality};
use crate::texture::{Cubemap, Equirect};
use crate::Result;
use glam::DVec3;
use rayon::prelude::*;
use std::fmt::Write as _;

/// The mean of the cube `top` along the great circle perpendicular to `r`, exactly for
/// the piecewise-constant cube: the circle's crossings with every grid line of every
/// face (each a plane through the origin), sorted, and each piece's value (its
/// midpoint's texel) times its angle (f64).
#[must_use]
pub fn exact_ring(top: &Cubemap, r: DVec3) -> [f64; 3] {
    use std::f64::consts::{PI, TAU};
    let n = top.size;
    let t = r.any_orthonormal_vector();
    let b = r.cross(t);
    let mut cuts = vec![0.0, TAU];
    for face in CubeFace::ALL {
        let o = face.direction(0.0, 0.0);
        let (u, v) = (face.direction(1.0, 0.0) - o, face.direction(0.0, 1.0) - o);
        for k in 0..=n {
            let c = 2.0 * f64::from(k) / f64::from(n) - 1.0;
            for q in [u - c * o, v - c * o] {
                let a = (-q.dot(t)).atan2(q.dot(b));
                cuts.push(a.rem_euclid(TAU));
                cuts.push((a + PI).rem_euclid(TAU));
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut acc = [0.0f64; 3];
    for p in cuts.windows(2) {
        let (a0, a1) = (p[0], p[1]);
        if a1 <= a0 {
            continue;
        }
        let m = 0.5 * (a0 + a1);
        let (f, i, j) = direction_to_cube_texel(t * m.cos() + b * m.sin(), n);
        let l = top.get(f, i, j);
        for c in 0..3 {
            acc[c] += f64::from(l[c]) * (a1 - a0);
        }
    }
    acc.map(|v| v / TAU)
}

/// Texels brighter than this many times the probe's mean luminance are split
/// ([`CharlieReference::new`]) ...
pub const BRIGHT_RATIO: f64 = 4.0;
/// ... into this many sub-texels per side.
pub const BRIGHT_SPLIT: u32 = 8;

/// The brute-force Charlie prefilter of one probe: every texel's (direction, solid
/// angle, radiance), and the level-0 reference (the probe box-filtered by the fine
/// rule) for the ring.
pub struct CharlieReference {
    texels: Vec<(DVec3, f64, [f64; 3])>,
    top: Cubemap,
}

impl CharlieReference {
    /// The reference of `probe`, its ring on a level 0 of face `face`. Texels brighter
    /// than [`BRIGHT_RATIO`] times the mean luminance are summed as [`BRIGHT_SPLIT`]^2
    /// sub-texels of the probe's grid refined (centres and exact solid angles): at their
    /// centres alone a 256 x 128 sun probe's mip 1 read 18 % off at p99 against the same
    /// probe refined 4 x 4. Over the dim ones the numerator's and denominator's errors
    /// cancel.
    #[must_use]
    pub fn new(probe: &Equirect, face: u32) -> Self {
        let (w, h) = (probe.width, probe.height);
        let lum = |t: [f32; 3]| {
            (0..3)
                .map(|c| crate::texture::equirect::LUMINANCE[c] * f64::from(t[c]))
                .sum::<f64>()
        };
        let mean = crate::plan::source::mean_luminance(probe);
        let texels = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let t = probe.texel((y * w + x) as usize);
                let s = if lum(t) > BRIGHT_RATIO * mean {
                    BRIGHT_SPLIT
                } else {
                    1
                };
                let rad = t.map(f64::from);
                (0..s * s).map(move |p| {
                    let (xs, ys) = (x * s + p % s, y * s + p / s);
                    (
                        equirect_texel_direction(xs, ys, w * s, h * s),
                        equirect_texel_solid_angle(ys, w * s, h * s),
                        rad,
                    )
                })
            })
            .collect();
        let (top, _) = crate::backend::cpu::resample::area_resample_masked(
            probe,
            face,
            None,
            crate::plan::fast::AreaRule::FINE,
        );
        CharlieReference { texels, top }
    }

    /// C(R, r): mip 0 (r = 0) the exact ring mean, else the kernel-weighted mean over
    /// every probe texel.
    #[must_use]
    pub fn at(&self, rd: DVec3, r: f64) -> [f64; 3] {
        if r == 0.0 {
            return exact_ring(&self.top, rd);
        }
        let mut num = [0.0f64; 3];
        let mut den = 0.0;
        for (l, omega, rad) in &self.texels {
            let k = kernel(rd.dot(*l), r * r) * omega;
            for c in 0..3 {
                num[c] += k * rad[c];
            }
            den += k;
        }
        num.map(|v| v / den)
    }

    /// The whole reference mip of roughness `r` at face `size`.
    #[must_use]
    pub fn cube(&self, size: u32, r: f64) -> Cubemap {
        let texels = Cubemap::texel_directions(size)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(_, _, _, rd)| self.at(rd, r).map(|v| v as f32))
            .collect();
        Cubemap { size, texels }
    }

    /// `cube` (a mip of roughness `r`) against the reference at a seeded draw of
    /// `count` texels and at the brightest 1 % of `cube` (at most `count`): (random,
    /// bright).
    #[must_use]
    pub fn check(&self, cube: &Cubemap, r: f64, count: usize, seed: u64) -> [CubeError; 2] {
        let n = cube.size;
        let all: Vec<(CubeFace, u32, u32)> = Cubemap::texel_directions(n)
            .map(|(f, i, j, _)| (f, i, j))
            .collect();
        let mut rng = SplitMix64::new(seed);
        let random: Vec<_> = (0..count.min(all.len()))
            .map(|_| all[(rng.next_u64() % all.len() as u64) as usize])
            .collect();
        let lum = |t: &[f32; 3]| 0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2];
        let mut order: Vec<usize> = (0..all.len()).collect();
        order.sort_by(|&a, &b| lum(&cube.texels[b]).total_cmp(&lum(&cube.texels[a])));
        let bright: Vec<_> = order[..(all.len() / 100).clamp(1, count)]
            .iter()
            .map(|&k| all[k])
            .collect();
        [random, bright].map(|at| {
            let want: Vec<[f64; 3]> = at
                .par_iter()
                .map(|&(f, i, j)| {
                    self.at(crate::math::direction::cube_texel_direction(f, i, j, n), r)
                })
                .collect();
            sampled_error(cube, &at, &want)
        })
    }
}

/// One input of the Charlie section: a probe file, or a generated member
/// ([`super::family`]).
pub enum CharlieInput {
    /// A probe on disk.
    File(std::path::PathBuf),
    /// A member of the generated sun family.
    Member(super::family::Member),
}

impl CharlieInput {
    /// Its name in the table and the probe.
    fn load(&self) -> Result<(String, Equirect)> {
        match self {
            CharlieInput::File(path) => {
                let bytes = std::fs::read(path).map_err(|e| crate::Error::io(path, e))?;
                let probe = crate::io::decode_probe(path, &bytes)?;
                let name = path.file_name().map_or_else(
                    || path.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                );
                Ok((name, probe))
            }
            CharlieInput::Member(m) => Ok((m.name.clone(), m.probe())),
        }
    }
}

/// One preset's and face's worst over the inputs.
#[derive(Clone, Copy, Debug, Default)]
struct Worst {
    random: f64,
    p99: f64,
    bright: f64,
    seconds: f64,
}

/// The Charlie section as markdown: per preset and face the worst over every input,
/// then per input, preset and face every mip's median time over `runs` in-process CPU
/// bakes and its error at 512 random and the brightest texels.
///
/// # Errors
/// As the bake and the probe's decode.
pub fn charlie_section(
    inputs: &[CharlieInput],
    presets: &[Preset],
    faces: &[u32],
    runs: usize,
    say: &dyn Fn(&str),
) -> Result<String> {
    let mut text = String::new();
    let cases: Vec<(Preset, u32)> = presets
        .iter()
        .flat_map(|p| faces.iter().map(move |f| (*p, *f)))
        .collect();
    let mut worst = vec![Worst::default(); cases.len()];
    for input in inputs {
        let (name, probe) = input.load()?;
        for (&(preset, face), worst) in cases.iter().zip(&mut worst) {
            let mut settings = BakeSettings::build(&BakeOptions {
                size: face,
                outputs: vec![Output::Charlie],
                quality: Quality::Fast(preset),
                ..BakeOptions::default()
            })?;
            let pn = preset.name();
            settings.charlie_lut = None;
            let report = |_p: Progress| {};
            let mut times: Vec<Vec<f64>> = Vec::new();
            let mut cubes = Vec::new();
            for _ in 0..runs.max(1) {
                let mut clock = StageClock::new(0, &report);
                let p = compute(
                    &probe,
                    &settings,
                    &Backend::Cpu,
                    &|_| unreachable!(),
                    &mut clock,
                )?;
                let t: Vec<f64> = clock
                    .stages
                    .iter()
                    .filter(|(s, _)| matches!(s, Stage::Charlie { .. }))
                    .map(|(_, t)| *t)
                    .collect();
                times.push(t);
                cubes = p.charlie;
            }
            let reference = CharlieReference::new(&probe, face);
            let mut total = 0.0;
            for (m, cube) in cubes.iter().enumerate() {
                let r = settings.plan.levels[m].perceptual_roughness;
                let mut t: Vec<f64> = times.iter().filter_map(|v| v.get(m).copied()).collect();
                t.sort_by(f64::total_cmp);
                let median = t.get(t.len() / 2).copied().unwrap_or(0.0);
                total += median;
                let [random, bright] = reference.check(cube, r, 512, 0xC4A7 + m as u64);
                worst.random = worst.random.max(random.rel_rmse);
                worst.p99 = worst.p99.max(random.p99_rel);
                worst.bright = worst.bright.max(bright.rel_rmse);
                let _ = writeln!(
                    text,
                    "| {name} | {pn} | {face} | {m} | {r:.3} | {:.3} | {:.3} | {:.3} | {median:.3} |",
                    100.0 * random.rel_rmse,
                    100.0 * random.p99_rel,
                    100.0 * bright.rel_rmse
                );
                say(&format!(
                    "charlie {name} {pn} face {face} mip {m}: {:.3} % (p99 {:.3} %, bright {:.3} %) in {median:.3} s",
                    100.0 * random.rel_rmse,
                    100.0 * random.p99_rel,
                    100.0 * bright.rel_rmse
                ));
            }
            worst.seconds = worst.seconds.max(total);
            let _ = writeln!(
                text,
                "| {name} | {pn} | {face} | all | | | | | **{total:.3}** |"
            );
        }
    }
    let mut head = String::new();
    let _ = writeln!(
        head,
        "## The Charlie (sheen) cube\n\n\
         Every mip against the brute force (`bench::charlie`, f64: every probe texel, or on \
         mip 0 the exact ring through the level-0 reference) at 512 seeded random texels \
         (rel-RMSE, p99 per texel) and at the brightest 1 % of the mip (at most 512; \
         rel-RMSE). Time: median of {runs} in-process CPU bakes of the Charlie chain \
         (level 0 and the pyramid, shared with the specular cube, not included), this \
         machine, shared. Inputs: {}.\n\n\
         ### The worst over every input, per preset and face\n\n\
         | preset | face | worst random rel-RMSE % | worst p99 % | worst brightest rel-RMSE % | slowest chain (s) |\n\
         |---|---|---|---|---|---|",
        inputs.len()
    );
    for (&(preset, face), w) in cases.iter().zip(&worst) {
        let _ = writeln!(
            head,
            "| {} | {face} | {:.3} | {:.3} | {:.3} | {:.3} |",
            preset.name(),
            100.0 * w.random,
            100.0 * w.p99,
            100.0 * w.bright,
            w.seconds
        );
    }
    let _ = writeln!(
        head,
        "\n### Every input, every mip\n\n\
         | probe | preset | face | mip | r | random rel-RMSE % | p99 % | brightest rel-RMSE % | time (s) |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    Ok(head + &text)
}

//! The Filament target (google/filament; cmgen's `--deploy`/`--format=ktx` output as
//! `ktxreader` and `IndirectLight` read it): `filament_ibl.ktx`, a KTX1 cube with the
//! specular chain at Filament's mapping (m/(M-1) = r(2-r), the shader's
//! `perceptualRoughnessToLod`), in the contract's orientation (Filament samples the
//! world direction with the GL face rule cmgen's faces follow: `plan::target`), with
//! the SH in its key/value `sh` (cmgen's form: `r g b\n` per coefficient, L00 first,
//! what `Ktx1Bundle::getSphericalHarmonics` parses for
//! `IndirectLight::Builder::irradiance(3, sh)`); `filament_skybox.ktx`, level 0 as a
//! one-level KTX1 cube (cmgen's `_skybox.ktx`); `sh.txt`, the same SH in cmgen's
//! `--sh-shader` text (`outputSh`). The smallest face is `--min-face` (cmgen's own
//! default, `IBL_DEFAULT_MIN_LOD_SIZE`, is 16; Filament reads any level count).

use crate::bake::compute::BakeProducts;
use crate::bake::target::engine_chain;
use crate::bake::write::{write_file, WrittenFile};
use crate::io::ktx1::{encode, Ktx1Texture};
use crate::plan::settings::BakeSettings;
use crate::plan::target::{filament_sh, Target};
use crate::texture::Cubemap;
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The IBL cube.
pub const IBL: &str = "filament_ibl.ktx";
/// The skybox cube.
pub const SKYBOX: &str = "filament_skybox.ktx";

/// cmgen's names of the nine coefficients (`outputSh`: "L" + l + m).
const NAMES: [&str; 9] = [
    "L00", "L1-1", "L10", "L11", "L2-2", "L2-1", "L20", "L21", "L22",
];

/// The KTX1 `sh` value: cmgen writes `v.r << " " << v.g << " " << v.b << "\n"` per
/// coefficient; written here with f32's shortest round-trip digits (`strtof` reads
/// them back exactly).
#[must_use]
pub fn ktx_sh_value(sh: &[[f64; 3]; 9]) -> String {
    let mut s = String::new();
    for c in sh {
        let [r, g, b] = c.map(|v| v as f32);
        let _ = writeln!(s, "{r} {g} {b}");
    }
    s
}

/// `sh.txt` as cmgen's `outputSh` writes it with `--sh-shader` (`std::fixed`,
/// `setprecision(15)`, `setw(18)`).
#[must_use]
pub fn sh_txt(sh: &[[f64; 3]; 9]) -> String {
    let mut s = String::new();
    for (c, name) in sh.iter().zip(NAMES) {
        let _ = writeln!(
            s,
            "({:>18.15}, {:>18.15}, {:>18.15}); // {name}, irradiance, pre-scaled base",
            c[0], c[1], c[2]
        );
    }
    s
}

fn cube(
    levels: &[Cubemap],
    settings: &BakeSettings,
    meta: BTreeMap<String, String>,
) -> Ktx1Texture {
    Ktx1Texture {
        format: Target::Filament.cube_format(settings.format),
        width: levels[0].size,
        faces: 6,
        levels: levels.iter().map(Cubemap::to_rgba).collect(),
        metadata: meta,
    }
}

/// Writes the Filament files into `dir`.
///
/// # Errors
/// [`Error::InvalidParameter`] without the specular chain and SH (`IndirectLight`
/// takes both), [`Error::Io`], [`Error::Encode`].
pub fn write(
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    let (Some(sh), false) = (&products.sh9, products.specular.is_empty()) else {
        return Err(Error::invalid(
            "--target",
            "filament",
            "needs the specular and sh9 outputs (IndirectLight takes reflections and SH)",
        ));
    };
    let f_sh = filament_sh(sh);
    // The identity (Target::mirror is None), kept so the decision stays in plan::target.
    let chain = engine_chain(Target::Filament, &products.specular);
    let mut warnings = Vec::new();
    let mut files = Vec::new();
    let meta = BTreeMap::from([
        ("KTXwriter".to_string(), crate::PRODUCER.to_string()),
        ("sh".to_string(), ktx_sh_value(&f_sh)),
    ]);
    for (name, levels, meta) in [
        (IBL, &chain[..], meta),
        (SKYBOX, &chain[..1], BTreeMap::new()),
    ] {
        let (bytes, report) = encode(&cube(levels, settings, meta))?;
        if report.clamped_high > 0 {
            let format = Target::Filament.cube_format(settings.format);
            warnings.push(format!(
                "filament/{name}: {} channel values exceed {} ({}) and were clamped",
                report.clamped_high,
                format.max_value(),
                format.name()
            ));
        }
        files.push(write_file(dir, name, &bytes)?);
    }
    files.push(write_file(dir, "sh.txt", sh_txt(&f_sh).as_bytes())?);
    Ok((files, warnings))
}

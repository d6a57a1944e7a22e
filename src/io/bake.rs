//! Writing a bake's products into the output folder, each atomically.

use crate::bake::lut::LutPlan;
use crate::bake::manifest::{self, ManifestFiles};
use crate::bake::metadata::lut_metadata;
use crate::bake::pipeline::{BakeProducts, BakeSettings, Output};
use crate::bake::plan::SpecularPlan;
use crate::io::atomic::write_atomic;
use crate::io::ktx2::{self, KtxFormat, KtxTexture};
use crate::texture::Cubemap;
use crate::{Error, Result};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;

/// A written file and its size.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WrittenFile {
    /// File name inside the output folder.
    pub name: String,
    /// Bytes.
    pub bytes: u64,
}

/// sha256 of a file's bytes, hex.
///
/// # Errors
/// [`Error::Io`] if it cannot be read.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Writes `bytes` as `dir/name` atomically and records it.
fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<WrittenFile> {
    write_atomic(&dir.join(name), bytes)?;
    Ok(WrittenFile {
        name: name.to_string(),
        bytes: bytes.len() as u64,
    })
}

fn cube_metadata(
    quantity: &str,
    settings: &BakeSettings,
    source_hash: &str,
) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("KTXwriter".to_string(), crate::PRODUCER.to_string()),
        ("iblbake.quantity".to_string(), quantity.to_string()),
        ("iblbake.source.sha256".to_string(), source_hash.to_string()),
        ("iblbake.settings".to_string(), settings.describe()),
        ("iblbake.backend".to_string(), settings.backend.clone()),
        (
            "iblbake.axes".to_string(),
            "glTF: right-handed, +Y up; faces +X, -X, +Y, -Y, +Z, -Z (docs/conventions.md)"
                .to_string(),
        ),
    ])
}

fn write_cube(
    dir: &Path,
    name: &str,
    levels: &[Cubemap],
    format: KtxFormat,
    metadata: BTreeMap<String, String>,
    warnings: &mut Vec<String>,
) -> Result<WrittenFile> {
    let tex = KtxTexture {
        format,
        width: levels[0].size,
        height: levels[0].size,
        faces: 6,
        levels: levels.iter().map(Cubemap::to_rgba).collect(),
        metadata,
        zstd_level: None,
    };
    let (bytes, report) = ktx2::encode(&tex)?;
    if report.clamped_high > 0 {
        warnings.push(format!(
            "{name}: {} channel values exceed {} ({}) and were clamped; use --format rgba32f to keep them",
            report.clamped_high,
            format.max_value(),
            format.name()
        ));
    }
    write_file(dir, name, &bytes)
}

/// Writes every product into `dir`; returns the files written and warnings.
///
/// # Errors
/// [`Error::Io`] naming the file that could not be written, [`Error::Encode`].
pub fn write_bake(
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
    plan: &SpecularPlan,
    source_hash: &str,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    if !products.specular.is_empty() {
        let mut meta = cube_metadata("specular", settings, source_hash);
        meta.insert(
            "iblbake.roughness.mapping".into(),
            format!("{} ({})", plan.mapping.name(), plan.mapping.formula()),
        );
        meta.insert("iblbake.roughness.per_mip".into(), plan.roughness_list());
        files.push(write_cube(
            dir,
            "specular.ktx2",
            &products.specular,
            settings.format,
            meta,
            &mut warnings,
        )?);
    }
    if let Some(irr) = &products.irradiance {
        let mut meta = cube_metadata("irradiance", settings, source_hash);
        meta.insert(
            "iblbake.irradiance".into(),
            "I(n) = (1/pi) Integral L max(n.l, 0) dl".into(),
        );
        files.push(write_cube(
            dir,
            "irradiance.ktx2",
            std::slice::from_ref(irr),
            settings.format,
            meta,
            &mut warnings,
        )?);
    }
    if let (Some(sh), true) = (&products.sh9, settings.outputs.has(Output::Sh)) {
        let v = serde_json::json!({
            "producer": crate::PRODUCER,
            "quantity": "irradiance-sh9",
            "convention": "docs/conventions.md: I(n) = sum_k c_k Y_k(n); Y0 = 0.282095, Y1 = 0.488603 y, Y2 = 0.488603 z, Y3 = 0.488603 x, Y4 = 1.092548 xy, Y5 = 1.092548 yz, Y6 = 0.315392 (3z^2 - 1), Y7 = 1.092548 xz, Y8 = 0.546274 (x^2 - y^2); cosine convolution and 1/pi applied",
            "source_sha256": source_hash,
            "settings": settings.describe(),
            "coefficients": sh.iter().map(|c| c.to_vec()).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&v).unwrap_or_default() + "\n";
        files.push(write_file(dir, "sh9.json", text.as_bytes())?);
    }
    for lut in &products.luts {
        let plan = LutPlan::new(lut.width, lut.height, lut.variant)?;
        let mut meta = lut_metadata(&plan, "rg16f");
        // The bake's LUTs always come from the CPU kernel (or its cache).
        meta.insert("iblbake.backend".into(), "cpu".into());
        for ext in ["png", "ktx2"] {
            let name = format!("brdf_{}.{ext}", lut.variant.name());
            let bytes = crate::io::write_lut(&dir.join(&name), lut, &meta, KtxFormat::Rg16f, None)?;
            files.push(WrittenFile { name, bytes });
        }
    }
    if settings.outputs.has(Output::Manifest) {
        let mf = ManifestFiles {
            specular: "specular.ktx2".into(),
            irradiance: "irradiance.ktx2".into(),
            brdf: "brdf_schlick.png".into(),
        };
        let r: Vec<f64> = plan.levels.iter().map(|l| l.perceptual_roughness).collect();
        let sh = products.sh9.unwrap_or([[0.0; 3]; 9]);
        for (name, text) in [
            (
                "ibl.gltf.json",
                manifest::gltf(&mf, plan.mapping.formula(), &r, "schlick", &sh),
            ),
            ("ibl.x3d", manifest::x3d(&mf)),
        ] {
            files.push(write_file(dir, name, text.as_bytes())?);
        }
    }
    Ok((files, warnings))
}

/// One whole bake of a probe file into a folder, as `iblbake bake` and `iblbake bench`
/// run it.
#[derive(Clone, Debug)]
pub struct BakeRun {
    /// The products, with `stage_seconds` from "decode" to "write".
    pub products: BakeProducts,
    /// The files written.
    pub files: Vec<WrittenFile>,
    /// Warnings (f16 overflow, clamped negatives), one line each.
    pub warnings: Vec<String>,
    /// sha256 of the probe file.
    pub source_hash: String,
    /// What preparing the probe changed.
    pub probe_report: crate::bake::probe::ProbeReport,
}

/// Reads, validates and bakes `probe` into `output` (created if missing): decode,
/// [`crate::bake::probe::prepare`], [`crate::bake::pipeline::compute`], [`write_bake`].
/// The LUTs come from the cache in `lut_cache` when given.
///
/// # Errors
/// Any error of the steps, naming the file concerned.
pub fn run_bake(
    probe: &Path,
    output: &Path,
    settings: &BakeSettings,
    plan: &SpecularPlan,
    lut_cache: Option<&Path>,
    progress: &dyn Fn(&str),
    gpu: Option<&crate::backend::gpu::GpuContext>,
) -> Result<BakeRun> {
    let t = std::time::Instant::now();
    let mut equirect = crate::io::read_probe(probe)?;
    let decode_s = t.elapsed().as_secs_f64();
    let probe_report = crate::bake::probe::prepare(&mut equirect, probe, settings.sanitize)?;
    let source_hash = sha256_file(probe)?;
    let luts = |p: &LutPlan| {
        crate::io::lut_cache::load_or_build(lut_cache, p, || {
            crate::backend::cpu::brdf_lut::brdf_lut(p)
        })
    };
    let mut products =
        crate::bake::pipeline::compute(&equirect, settings, plan, progress, &luts, gpu)?;
    products
        .stage_seconds
        .insert(0, ("decode".into(), decode_s));
    if !output.is_dir() {
        std::fs::create_dir(output).map_err(|e| Error::io(output, e))?;
    }
    let t = std::time::Instant::now();
    let (files, mut warnings) = write_bake(output, &products, settings, plan, &source_hash)?;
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
    Ok(BakeRun {
        products,
        files,
        warnings,
        source_hash,
        probe_report,
    })
}

//! The X3DOM target (1.8.3, the paper's viewer; `../shared/paper.md` section 6.2):
//! `ibl.x3d` with a `PhysicalEnvironmentLight` whose `diffuse` and `specular` fields
//! (X3DOM 1.8.3 registers exactly these two `SFString` fields, plus `direction` and
//! shadow fields) name `diffuse.dds` (the contract's irradiance cube, read by
//! `diffuse = textureCube(diffuseEnvironmentMap, N).rgb`, i.e. I(n) times the base
//! colour) and `specular.dds` (the contract's linear chain, seven levels, read at
//! `lod = roughness * 6.0`), both with the Direct3D 9 header X3DOM's `DDSLoader`
//! reads (`io::dds::DdsHeader::D3d9`). X3DOM has no BRDF field: it binds its own LUT
//! (`x3dom.BRDF_LUT`, a data URL), so none is written.

use crate::bake::compute::BakeProducts;
use crate::bake::write::{write_file, WrittenFile};
use crate::io::dds::{encode_cube_with, DdsHeader};
use crate::plan::settings::BakeSettings;
use crate::plan::target::Target;
use crate::texture::Cubemap;
use crate::{Error, Result};
use std::path::Path;

/// The X3D document.
pub const X3D: &str = "ibl.x3d";

/// Writes the X3DOM files into `dir`.
///
/// # Errors
/// [`Error::InvalidParameter`] without the specular and irradiance cubes (the node
/// needs both), [`Error::Io`], [`Error::Encode`].
pub fn write(
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    let (Some(irr), false) = (&products.irradiance, products.specular.is_empty()) else {
        return Err(Error::invalid(
            "--target",
            "x3dom",
            "needs the specular and irradiance outputs (PhysicalEnvironmentLight reads both)",
        ));
    };
    let format = Target::X3dom.cube_format(settings.format);
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    for (name, chain) in [
        ("specular.dds", &products.specular[..]),
        ("diffuse.dds", std::slice::from_ref(irr)),
    ] {
        let levels: Vec<Vec<f32>> = chain.iter().map(Cubemap::to_rgba).collect();
        let (bytes, report) = encode_cube_with(format, chain[0].size, &levels, DdsHeader::D3d9)?;
        if report.clamped_high > 0 {
            warnings.push(format!(
                "x3dom/{name}: {} channel values exceed {} ({}) and were clamped",
                report.clamped_high,
                format.max_value(),
                format.name()
            ));
        }
        files.push(write_file(dir, name, &bytes)?);
    }
    let text = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- {producer}: X3DOM 1.8.3 PhysicalEnvironmentLight; specular mip m holds r = m / 6 (X3DOM reads lod = 6 r), diffuse is I(n) (docs/conventions.md); settings: {settings} -->
<X3D profile="Immersive" version="3.3">
  <Scene>
    <PhysicalEnvironmentLight diffuse="diffuse.dds" specular="specular.dds"></PhysicalEnvironmentLight>
  </Scene>
</X3D>
"#,
        producer = crate::PRODUCER.replace("--", "-"),
        settings = settings.describe().replace("--", "-"),
    );
    files.push(write_file(dir, X3D, text.as_bytes())?);
    Ok((files, warnings))
}

//! The Babylon.js target (9.x, its glTF loader's `EXT_lights_image_based`):
//! `ibl.gltf`, a glTF 2.0 document whose scene references one image-based light, and
//! one RGBD PNG per face per mip (`specular_<mip>_<face>.png`).
//!
//! What Babylon's loader does with it (`@babylonjs/loaders` 9.33.1,
//! `glTF/2.0/Extensions/EXT_lights_image_based.pure.js`): `RawCubeTexture` of
//! `specularImageSize` (line 82), `level = intensity` (86), the rotation quaternion
//! as the reflection matrix (88-95), `irradianceCoefficients` scaled by intensity and
//! 1/pi (99-101), and `lodGenerationScale = (imageData.length - 1) /
//! log2(specularImageSize)` (104). The faces go through `_UploadLevelsAsync`
//! (`@babylonjs/core` 9.37.1 `Misc/environmentTextureTools.pure.js`): each PNG becomes
//! a texture created with `invertY = true` and is drawn into its cube face by the
//! `rgbdDecode` post-process (`fromRGBD`) with `vUV = position * 0.5 + 0.5`, so the
//! face's row 0 is the image's last row: the PNG holds each face upside down.
//!
//! The loader never sets the cube's `gammaSpace`, so it keeps `BaseTexture`'s default
//! `true` and `PBRMaterial` applies `toLinearSpace` (x^2.2 with a default engine) to
//! the decoded radiance (`GAMMAREFLECTION`, [`crate::plan::target::BABYLON_GAMMA`]
//! with the source lines): the faces hold each texel's radiance pre-compensated,
//! [`crate::plan::target::babylon_radiance`] = c^(1/2.2), before the RGBD encoding, so that `ibl.gltf`
//! renders as loaded, with no application code.

use crate::bake::compute::BakeProducts;
use crate::bake::target::engine_chain;
use crate::bake::write::{write_file, WrittenFile};
use crate::math::direction::CubeFace;
use crate::plan::settings::BakeSettings;
use crate::plan::target::{babylon_radiance, babylon_sh, Target, BABYLON_GAMMA};
use crate::texture::Cubemap;
use crate::{Error, Result};
use std::path::Path;

/// The glTF document.
pub const GLTF: &str = "ibl.gltf";

/// The file name of mip `m`'s face `face`.
#[must_use]
pub fn face_file(m: usize, face: CubeFace) -> String {
    format!(
        "specular_{m}_{}.png",
        face.name()
            .to_lowercase()
            .replace('+', "p")
            .replace('-', "n")
    )
}

/// The texels of `face` of `cube` as the PNG stores them before RGBD: last row first
/// (see the module comment), each pre-compensated for Babylon's second linearisation.
fn png_rows(cube: &Cubemap, face: CubeFace) -> impl Iterator<Item = [f32; 3]> + '_ {
    let n = cube.size;
    (0..n)
        .rev()
        .flat_map(move |j| (0..n).map(move |i| babylon_radiance(cube.get(face, i, j))))
}

/// Writes the Babylon.js files into `dir`.
///
/// # Errors
/// [`Error::InvalidParameter`] without a specular chain or SH (Babylon needs both:
/// the loader throws without `irradianceCoefficients`), [`Error::Io`], [`Error::Encode`].
pub fn write(
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    let (Some(sh), false) = (&products.sh9, products.specular.is_empty()) else {
        return Err(Error::invalid(
            "--target",
            "babylon",
            "needs the specular and sh outputs (EXT_lights_image_based requires both)",
        ));
    };
    let chain = engine_chain(Target::Babylon, &products.specular);
    let mut files = Vec::new();
    let mut clamped = 0;
    let mut images = Vec::new();
    let mut mips = Vec::new();
    for (m, cube) in chain.iter().enumerate() {
        let mut faces = Vec::new();
        for face in CubeFace::ALL {
            let name = face_file(m, face);
            let (bytes, c) = crate::io::png::encode_rgbd(cube.size, png_rows(cube, face))?;
            clamped += c;
            files.push(write_file(dir, &name, &bytes)?);
            faces.push(images.len());
            images.push(serde_json::json!({ "uri": name, "mimeType": "image/png" }));
        }
        mips.push(faces);
    }
    let plan = &settings.plan;
    let doc = serde_json::json!({
        "asset": { "version": "2.0", "generator": crate::PRODUCER },
        "extensionsUsed": ["EXT_lights_image_based"],
        "scene": 0,
        "scenes": [{ "name": "ibl", "extensions": { "EXT_lights_image_based": { "light": 0 } } }],
        "images": images,
        "extensions": {
            "EXT_lights_image_based": {
                "lights": [{
                    "name": "iblbake",
                    "intensity": 1.0,
                    "rotation": [0.0, 0.0, 0.0, 1.0],
                    "irradianceCoefficients": babylon_sh(sh).iter().map(|c| c.to_vec()).collect::<Vec<_>>(),
                    "specularImageSize": plan.levels[0].size,
                    "specularImages": mips,
                }]
            }
        },
        "extras": {
            "iblbake": {
                "settings": settings.describe(),
                "roughnessMapping": plan.mapping.formula(),
                "roughnessPerMip": plan.levels.iter().map(|l| l.perceptual_roughness).collect::<Vec<_>>(),
                "faces": "mirrored in x for Babylon's left-handed world (value at d is the contract's at (-x, y, z)); each PNG holds its face last row first; RGBD of the radiance^(1/2.2), for the loader's cube stays gammaSpace = true: radiance = pow(pow(png / 255, 2.2) / (a / 255), 2.2)",
                "irradianceCoefficients": "Babylon's basis at (-x, y, z): pi x the contract's SH9 with signs + - + + - - + + +",
            }
        }
    });
    let text = serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n";
    files.push(write_file(dir, GLTF, text.as_bytes())?);
    let mut warnings = Vec::new();
    if clamped > 0 {
        warnings.push(format!(
            "babylon: {clamped} specular texels exceed RGBD's range ({:.0}: 255 once \
             pre-compensated, 255^2.2) and were clamped",
            f64::from(crate::io::png::RGBD_MAX).powf(BABYLON_GAMMA)
        ));
    }
    Ok((files, warnings))
}

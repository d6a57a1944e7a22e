//! The manifests that reference the baked files: the paper's `XYZ_image_based_lighting`
//! glTF (1.0-style) block with the textures, images and samplers it names, plus a
//! `XYZ_materials_pbr` example material (`../shared/paper.md`, section 6.1), and the
//! X3D `PhysicalEnvironmentLight` node (section 6.2).

use serde_json::json;

/// File names of the outputs a manifest points at.
#[derive(Clone, Debug)]
pub struct ManifestFiles {
    /// The specular cube.
    pub specular: String,
    /// The irradiance cube.
    pub irradiance: String,
    /// The BRDF LUT the manifest names (the paper's Schlick LUT or Smith).
    pub brdf: String,
    /// The Charlie (sheen) cube and its LUT, when baked. The paper's extension has no
    /// field for them, so they go into `extras.sheenCharlie`.
    pub charlie: Option<(String, String)>,
}

/// The glTF manifest. Conventions the paper leaves open are stated in `extras`:
/// roughness per mip, LUT axes and variant, SH convention.
#[must_use]
pub fn gltf(
    files: &ManifestFiles,
    roughness_formula: &str,
    roughness_per_mip: &[f64],
    lut_variant: &str,
    sh9: &[[f64; 3]; 9],
) -> String {
    let v = json!({
        "asset": { "version": "1.0", "generator": crate::PRODUCER },
        "extensionsUsed": ["XYZ_materials_pbr", "XYZ_image_based_lighting"],
        "images": {
            "env_diffuse_img": { "uri": files.irradiance },
            "env_specular_img": { "uri": files.specular },
            "env_brdf_img": { "uri": files.brdf }
        },
        "samplers": {
            "env_cube_sampler": { "magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071 },
            "env_brdf_sampler": { "magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071 }
        },
        "textures": {
            "env_diffuse_tex": { "source": "env_diffuse_img", "sampler": "env_cube_sampler", "target": 34067, "format": 6408, "internalFormat": 6408, "type": 5126 },
            "env_specular_tex": { "source": "env_specular_img", "sampler": "env_cube_sampler", "target": 34067, "format": 6408, "internalFormat": 6408, "type": 5126 },
            "env_brdf_tex": { "source": "env_brdf_img", "sampler": "env_brdf_sampler", "target": 3553, "format": 6407, "internalFormat": 6407, "type": 5123 }
        },
        "materials": {
            "pbr_plastic": {
                "extensions": {
                    "XYZ_materials_pbr": {
                        "technique": "PBR",
                        "values": { "albedo": [0.8, 0.8, 0.8, 1.0], "metallic": 0.0, "roughness": 0.5 }
                    }
                }
            }
        },
        "extensions": {
            "XYZ_image_based_lighting": {
                "lights": {
                    "env_light": {
                        "type": "ibl_pbr",
                        "diffuse": "env_diffuse_tex",
                        "specular": "env_specular_tex",
                        "brdf": "env_brdf_tex",
                        "extras": {
                            "roughnessPerMip": roughness_per_mip,
                            "roughnessMapping": roughness_formula,
                            "brdfVariant": lut_variant,
                            "brdfAxes": "x: NdotV = (i + 0.5) / width; y: perceptual roughness (j + 0.5) / height; R = A, G = B",
                            "irradianceSH9": sh9,
                            "irradianceSH9Convention": "docs/conventions.md: I(n) = sum c_k Y_k(n), real SH, order Y0, Y1 (y), Y2 (z), Y3 (x), Y4 (xy), Y5 (yz), Y6 (3z^2 - 1), Y7 (xz), Y8 (x^2 - y^2); cosine convolution and 1/pi applied",
                            "axes": "glTF: right-handed, +Y up; cube faces +X, -X, +Y, -Y, +Z, -Z"
                        }
                    }
                }
            }
        },
        "scene": "default_scene",
        "scenes": { "default_scene": { "ibl": ["env_light"] } }
    });
    let mut v = v;
    if let Some((cube, lut)) = &files.charlie {
        v["extensions"]["XYZ_image_based_lighting"]["lights"]["env_light"]["extras"]
            ["sheenCharlie"] = json!({
            "cube": cube,
            "lut": lut,
            "lutChannel": "B (R = G = 0): min(1, sheen albedo E); x: NdotV = (i + 0.5) / width, y: sheen roughness (j + 0.5) / height",
            "roughnessPerMip": roughness_per_mip,
            "roughnessMapping": roughness_formula,
            "definition": "docs/conventions.md, Charlie (sheen) cube: the Khronos glTF Sample Renderer's Charlie prefilter; level 0 the limit r -> 0+"
        });
    }
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The X3D document with the paper's `PhysicalEnvironmentLight` node.
#[must_use]
pub fn x3d(files: &ManifestFiles) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- {producer}: PhysicalEnvironmentLight (paper section 6.2) -->
<X3D profile="Immersive" version="3.3">
  <Scene>
    <PhysicalEnvironmentLight>
      <ImageCubeMapTexture url="&quot;{irr}&quot;" containerField="diffuse" />
      <ImageCubeMapTexture url="&quot;{spec}&quot;" containerField="specular" />
      <ImageTexture url="&quot;{brdf}&quot;" containerField="brdf" />
    </PhysicalEnvironmentLight>
  </Scene>
</X3D>
"#,
        producer = xml_attr(crate::PRODUCER),
        irr = xml_attr(&files.irradiance),
        spec = xml_attr(&files.specular),
        brdf = xml_attr(&files.brdf),
    )
}

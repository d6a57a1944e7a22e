//! Engine targets (`bake --target`): what each engine loads as is, decided once here
//! and applied to the contract bake's products by `bake::target`. Every deviation from
//! the contract (docs/conventions.md, "Targets") is one of these decisions: the
//! roughness per mip the engine's lookup implies, the world axis its cube lookup
//! negates, the container. The bake runs once per distinct mapping; a target only
//! transforms and encodes.

use crate::plan::specular::RoughnessMapping;
use crate::texture::PixelFormat;
use glam::DVec3;

/// An engine (or the contract) to write a bake for.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Target {
    /// The contract's files (docs/conventions.md), unchanged.
    Contract,
    /// three.js (r187): a prefiltered `CompressedCubeTexture` (`isPMREMTexture`)
    /// mirrored in x, Filament's mapping, and an ES-module loader.
    Three,
    /// Babylon.js (9.x): glTF 2.0 `EXT_lights_image_based`, RGBD PNG faces, SH x pi.
    Babylon,
    /// X3DOM 1.8.3: the paper's `PhysicalEnvironmentLight` with Direct3D 9 DDS cubes
    /// and a seven-level chain.
    X3dom,
    /// Bevy (`bevy_pbr` `environment_map.wgsl`): KTX2 cubes mirrored in z, linear
    /// mapping, the irradiance cube as `diffuse_map`.
    Bevy,
}

impl Target {
    /// The folder name (with several targets) and the `--target` name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Target::Contract => "contract",
            Target::Three => "three",
            Target::Babylon => "babylon",
            Target::X3dom => "x3dom",
            Target::Bevy => "bevy",
        }
    }

    /// The roughness per mip this engine's lookup reads (`user`: `--roughness-map`,
    /// kept by the contract).
    ///
    /// - three.js r187 `envmap_common_pars_fragment.glsl.js`: `roughnessToMip(r) =
    ///   ENVMAP_MAX_LOD * r * (2.0 - r)` ("Matches Filament's perceptualRoughnessToLod"):
    ///   [`RoughnessMapping::Filament`].
    /// - Babylon.js 9.x `pbrBlockReflection`: `reflectionLOD = getLodFromAlphaG(size,
    ///   alphaG) * vReflectionMicrosurfaceInfos.y + .z` with `getLodFromAlphaG =
    ///   log2(size * alphaG)` (`pbrIBLFunctions`), alphaG = r^2 + 0.0005, and the glTF
    ///   loader's `lodGenerationScale = (imageData.length - 1) /
    ///   Math.log2(light.specularImageSize)`, offset 0 (`EXT_lights_image_based.pure.js`
    ///   line 104): [`RoughnessMapping::Babylon`].
    #[must_use]
    pub fn mapping(self, user: RoughnessMapping) -> RoughnessMapping {
        match self {
            Target::Contract => user,
            // Bevy `environment_map.wgsl` (bevyengine/bevy 0217952):
            // `radiance_level = perceptual_roughness * f32(textureNumLevels(..) - 1u)`.
            Target::X3dom | Target::Bevy => RoughnessMapping::Linear,
            Target::Three => RoughnessMapping::Filament,
            Target::Babylon => RoughnessMapping::Babylon,
        }
    }

    /// The world axis the engine negates before its cube lookup (`None`: it samples
    /// the contract's direction). The target's cube holds the contract's value of the
    /// mirrored direction, so the engine's lookup lands on the contract's value.
    ///
    /// - three.js r187 `WebGLMaterials.js` lines 238-250: for a `CubeTexture` that is
    ///   not a render target, `envMapRotation.premultiply(_m)` with `_m = diag(-1, 1,
    ///   1)` (line 9): the lookup is at (-x, y, z).
    /// - Babylon.js glTF loader (`glTFLoader.pure.js` lines 577-579): a left-handed
    ///   scene gets a root node rotated 180 degrees about y and scaled (1, 1, -1), so
    ///   a glTF direction (x, y, z) is (-x, y, z) in Babylon's world, where the cube
    ///   is sampled.
    #[must_use]
    pub fn mirror(self) -> Option<Axis> {
        match self {
            // X3DOM 1.8.3 samples at the world reflection vector (`R = reflect(-V, N)`,
            // `N = (mat_vi * vec4(normal, 0.0)).rgb`, in its PBR fragment shader) and
            // uploads the DDS faces +X..-Z to TEXTURE_CUBE_MAP_POSITIVE_X.. in order
            // (`DDSLoader`: `targets.push(34069)` ..., `tryDDSLoading`: `texImage2D`
            // per face and mip, rows as stored): the contract's orientation.
            Target::Contract | Target::X3dom => None,
            Target::Three | Target::Babylon => Some(Axis::X),
            // Bevy `environment_map.wgsl` (`compute_cubemap_sample_dir` and the
            // single-probe `compute_radiances`): "Cube maps are left-handed so we negate
            // the z coordinate", for the specular and the irradiance lookups.
            Target::Bevy => Some(Axis::Z),
        }
    }
}

impl Target {
    /// The cube pixel format written for `user` (`--format`).
    ///
    /// three.js r187 uploads an uncompressed `CompressedCubeTexture` with
    /// `texSubImage2D` only when its format is `RGBAFormat` (`WebGLTextures.js`,
    /// `uploadCubeTexture`: any other format goes to `compressedTexSubImage2D`), so its
    /// cubes are RGBA16F, or RGBA32F when asked for; the packed formats become RGBA16F.
    /// X3DOM 1.8.3's `DDSLoader._readFormat` reads float cubes only as FourCC 113
    /// (RGBA16F) or 116 (RGBA32F): the same rule.
    #[must_use]
    pub fn cube_format(self, user: PixelFormat) -> PixelFormat {
        match (self, user) {
            (Target::Three | Target::X3dom, PixelFormat::Rgba32f) => PixelFormat::Rgba32f,
            (Target::Three | Target::X3dom, _) => PixelFormat::Rgba16f,
            _ => user,
        }
    }

    /// The smallest specular face for a level-0 face `face` (`user`: `--min-face`).
    ///
    /// X3DOM 1.8.3's PBR fragment shader reads `float lod = roughness * 6.0;` then
    /// `textureCubeLodEXT(specularEnvironmentMap, R, lod)`: a fixed seven-level chain,
    /// so its smallest face is `face >> 6` (`--size` >= 64).
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming `--size` when the chain cannot have
    /// the engine's level count.
    pub fn min_face(self, face: u32, user: u32) -> crate::Result<u32> {
        match self {
            Target::X3dom if face < 64 => Err(crate::Error::invalid(
                "--size",
                face,
                "the x3dom target needs at least 64 (X3DOM reads lod = 6 r: seven mips)",
            )),
            Target::X3dom => Ok(face >> 6),
            _ => Ok(user),
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A world axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z
    Z,
}

/// `d` with its `axis` component negated (a reflection: its own inverse).
#[must_use]
pub fn mirror_direction(axis: Axis, d: DVec3) -> DVec3 {
    match axis {
        Axis::X => DVec3::new(-d.x, d.y, d.z),
        Axis::Y => DVec3::new(d.x, -d.y, d.z),
        Axis::Z => DVec3::new(d.x, d.y, -d.z),
    }
}

/// Babylon's SH coefficients (`irradianceCoefficients`) from the contract's `sh`.
///
/// Babylon 9.x: the loader scales the coefficients by 1/pi
/// (`convertIrradianceToLambertianRadiance`, `EXT_lights_image_based.pure.js` line
/// 101), and the PBR shader's default path (`pbrBRDFConfiguration`
/// `DEFAULT_USE_SPHERICAL_HARMONICS = true`) evaluates `sum L_k K_k p_k(n)`
/// (`harmonicsFunctions`, coefficients `preScaleForRendering`'d by
/// `SH3ylmBasisConstants`, `Maths/sphericalPolynomial.pure.js` lines 40-50, which
/// carry a minus sign on l1_-1, l1_1, l2_-1 and l2_1), as the outgoing radiance of a
/// white Lambertian surface, at Babylon's normal (-x, y, z) ([`Target::mirror`]).
/// The contract's I(n) is that radiance, so L_k = pi * c_k * (Y_k / K_k) * s_k, with
/// Y_k the contract's six-digit constants, K_k Babylon's exact ones, and s_k = -1 for
/// the basis functions odd in x (Y3 = x, Y4 = xy, Y7 = xz).
#[must_use]
pub fn babylon_sh(sh: &[[f64; 3]; 9]) -> [[f64; 3]; 9] {
    use std::f64::consts::PI;
    // SH3ylmBasisConstants, l00 .. l22.
    let q = |a: f64, b: f64| (a / (b * PI)).sqrt();
    let k = [
        q(1.0, 4.0),
        -q(3.0, 4.0),
        q(3.0, 4.0),
        -q(3.0, 4.0),
        q(15.0, 4.0),
        -q(15.0, 4.0),
        q(5.0, 16.0),
        -q(15.0, 4.0),
        q(15.0, 16.0),
    ];
    const ODD_IN_X: [f64; 9] = [1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 1.0];
    std::array::from_fn(|i| {
        let f = PI * crate::math::sh::SH9_NORM[i] / k[i] * ODD_IN_X[i];
        sh[i].map(|c| c * f)
    })
}

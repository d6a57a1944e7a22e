//! The three.js target (r187): `specular.ktx2`, the contract's chain at Filament's
//! mapping mirrored in x (`plan::target`), and `three-loader.js`, an ES module that
//! builds the `CompressedCubeTexture` three uses as is (`isPMREMTexture`: three's
//! `WebGLEnvironments.getPMREM` returns such a texture without re-filtering it, and
//! `WebGLPrograms` then compiles `ENVMAP_TYPE_PMREM` with `ENVMAP_MAX_LOD` = the
//! level count - 1). three's `KTX2Loader` turns an uncompressed cube into a 2D
//! `DataTexture` (r187 `KTX2Loader.js` line 1236, `UNCOMPRESSED_FORMATS`), hence the
//! loader. Diffuse: three's `getIBLIrradiance` reads the last mip times pi
//! (`envmap_physical_pars_fragment`), which at r = 1 (GGX with alpha = 1 is the
//! clamped cosine) is the contract's I(n) times pi, as three's Lambert BRDF expects.

use crate::bake::compute::BakeProducts;
use crate::bake::target::engine_chain;
use crate::bake::write::{chain_metadata, write_cube, write_file, WrittenFile};
use crate::plan::settings::BakeSettings;
use crate::plan::target::Target;
use crate::Result;
use std::path::Path;

/// The loader module written beside the cube.
pub const LOADER: &str = "three-loader.js";

/// The loader's source (three r187: `CompressedCubeTexture`, `ktx-parse` as three
/// ships it under `three/addons/libs/`).
const LOADER_JS: &str = r#"// Written by iblbake for three.js (r187): loads specular.ktx2 as a prefiltered
// environment that three uses as is. The cube is already mirrored in x for three's
// cube lookup (WebGLMaterials: envMapRotation * diag(-1, 1, 1)), and mip m holds the
// roughness three's roughnessToMip reads there (lod = (M - 1) r (2 - r)).
//
//   import { loadEnvironment } from './three-loader.js';
//   scene.environment = await loadEnvironment();
import {
  CompressedCubeTexture, CubeReflectionMapping, FloatType, HalfFloatType,
  LinearFilter, LinearMipmapLinearFilter, LinearSRGBColorSpace, RGBAFormat,
} from 'three';
import { read } from 'three/addons/libs/ktx-parse.module.js';

const TYPES = { 97: HalfFloatType, 109: FloatType }; // VK_FORMAT_R16G16B16A16_SFLOAT, R32G32B32A32

export async function loadEnvironment(url = new URL('./specular.ktx2', import.meta.url)) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const ktx = read(new Uint8Array(await response.arrayBuffer()));
  const type = TYPES[ktx.vkFormat];
  if (type === undefined || ktx.faceCount !== 6 || ktx.supercompressionScheme !== 0) {
    throw new Error(`${url}: not an iblbake three.js cube (vkFormat ${ktx.vkFormat}, ${ktx.faceCount} faces)`);
  }
  const faces = [];
  for (let face = 0; face < 6; face++) {
    const mipmaps = ktx.levels.map((level, m) => {
      const size = Math.max(1, ktx.pixelWidth >> m);
      const bytes = level.levelData;
      const faceBytes = bytes.byteLength / 6;
      const copy = bytes.slice(face * faceBytes, (face + 1) * faceBytes).buffer;
      const data = type === FloatType ? new Float32Array(copy) : new Uint16Array(copy);
      return { data, width: size, height: size };
    });
    faces.push({ mipmaps, width: ktx.pixelWidth, height: ktx.pixelHeight });
  }
  const texture = new CompressedCubeTexture(faces, RGBAFormat, type);
  texture.mapping = CubeReflectionMapping;
  texture.minFilter = LinearMipmapLinearFilter;
  texture.magFilter = LinearFilter;
  texture.generateMipmaps = false;
  texture.colorSpace = LinearSRGBColorSpace;
  texture.isPMREMTexture = true;
  texture.needsUpdate = true;
  return texture;
}
"#;

/// Writes the three.js files into `dir` (nothing without a specular chain).
///
/// # Errors
/// [`crate::Error::Io`], [`crate::Error::Encode`].
pub fn write(
    dir: &Path,
    products: &BakeProducts,
    settings: &BakeSettings,
    backend: &str,
    source_hash: &str,
) -> Result<(Vec<WrittenFile>, Vec<String>)> {
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    if products.specular.is_empty() {
        return Ok((files, warnings));
    }
    let chain = engine_chain(Target::Three, &products.specular);
    let mut meta = chain_metadata("specular", settings, backend, source_hash);
    meta.insert(
        "iblbake.target".into(),
        "three.js r187: mirrored in x (value at d is the contract's at (-x, y, z)); load with three-loader.js".into(),
    );
    files.push(write_cube(
        dir,
        "specular.ktx2",
        &chain,
        Target::Three.cube_format(settings.format),
        meta,
        &mut warnings,
    )?);
    files.push(write_file(dir, LOADER, LOADER_JS.as_bytes())?);
    Ok((files, warnings))
}

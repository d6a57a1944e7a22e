//! The Filament target: `filament_ibl.ktx` parsed here by the KTX 1.1 specification's
//! rules (not by the writer), sampled by Filament's lookup, and its SH evaluated by
//! Filament's shader, against the contract.

use super::{bakes, contract_at, engine_mirror_x, gpu_sample, ktx_levels, worst, Levels};
use crate::util::iblbake;
use glam::DVec3;
use iblbake::plan::specular::RoughnessMapping;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A KTX1 file as the specification lays it out.
struct Ktx1 {
    /// glType, glTypeSize, glFormat, glInternalFormat, glBaseInternalFormat.
    gl: [u32; 5],
    faces: u32,
    kv: HashMap<String, Vec<u8>>,
    levels: Levels,
}

/// Parses `path` by the KTX 1.1 specification (section 2): "identifier" `«KTX 11»\r\n
/// \x1A\n`; "endianness contains the number 0x04030201 written as a 32 bit integer";
/// the key/value data: "keyAndValueByteSize ... keyAndValue ... valuePadding" to a
/// multiple of 4; then `for each mipmap_level in numberOfMipmapLevels: UInt32
/// imageSize; for each array_element: for each face in numberOfFaces: ... Byte data
/// [format-specific-number-of-bytes]; Byte cubePadding[0-3]; Byte mipPadding[0-3]`,
/// with "imageSize is the number of bytes in each face" for a non-array cube (and of
/// the whole level otherwise). Texels: RGBA16F (glType HALF_FLOAT) or RGBA32F (FLOAT).
fn parse(path: &Path) -> Ktx1 {
    let b = std::fs::read(path).unwrap();
    let u = |at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    assert_eq!(
        b[..12],
        [0xAB, 0x4B, 0x54, 0x58, 0x20, 0x31, 0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A]
    );
    assert_eq!(u(12), 0x0403_0201, "little-endian");
    let gl = [u(16), u(20), u(24), u(28), u(32)];
    let (width, height, depth, array, faces, mips, kvlen) =
        (u(36), u(40), u(44), u(48), u(52), u(56), u(60) as usize);
    assert_eq!(
        (width, depth, array),
        (height, 0, 0),
        "a square, not 3D, not an array"
    );
    let mut kv = HashMap::new();
    let mut at = 64;
    while at < 64 + kvlen {
        let size = u(at) as usize;
        let entry = &b[at + 4..at + 4 + size];
        let nul = entry.iter().position(|&c| c == 0).unwrap();
        kv.insert(
            String::from_utf8(entry[..nul].to_vec()).unwrap(),
            entry[nul + 1..].to_vec(),
        );
        at += 4 + size + (3 - (size + 3) % 4);
    }
    assert_eq!(at, 64 + kvlen);
    let texel = match gl[0] {
        0x140B => 8,
        0x1406 => 16,
        t => panic!("glType {t:#x}"),
    };
    let mut levels = Vec::new();
    for m in 0..mips {
        let n = (width >> m).max(1) as usize;
        let image_size = u(at) as usize;
        at += 4;
        let face_bytes = if faces == 6 {
            image_size
        } else {
            image_size / faces as usize
        };
        assert_eq!(face_bytes, n * n * texel, "level {m} imageSize");
        let mut level = Vec::new();
        for _ in 0..faces {
            let face = &b[at..at + face_bytes];
            level.extend(face.chunks_exact(texel).map(|t| -> [f64; 3] {
                std::array::from_fn(|c| {
                    if texel == 8 {
                        f64::from(half::f16::from_le_bytes([t[2 * c], t[2 * c + 1]]).to_f32())
                    } else {
                        f64::from(f32::from_le_bytes(t[4 * c..4 * c + 4].try_into().unwrap()))
                    }
                })
            }));
            at += face_bytes + (3 - (face_bytes + 3) % 4);
        }
        at += (4 - at % 4) % 4;
        levels.push(level);
    }
    assert_eq!(at, b.len(), "nothing after the last level");
    Ktx1 {
        gl,
        faces,
        kv,
        levels,
    }
}

/// The Filament target bake (`--target filament`), once.
fn target() -> &'static PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = bakes().join("filament-target");
        let p = bakes().join("probe.exr");
        let size = super::SIZE.to_string();
        let min = super::MIN_FACE.to_string();
        let o = iblbake(
            &[
                "bake",
                p.to_str().unwrap(),
                "-o",
                dir.to_str().unwrap(),
                "--size",
                &size,
                "--min-face",
                &min,
                "--quality",
                "draft",
                "--target",
                "filament",
            ],
            Path::new(env!("CARGO_MANIFEST_DIR")),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        dir
    })
}

/// Filament's specular lookup (google/filament `shaders/src/light_indirect.fs`):
/// `prefilteredRadiance(r, perceptualRoughness)`: `lod =
/// perceptualRoughnessToLod(perceptualRoughness)` =
/// `frameUniforms.iblRoughnessOneLevel * perceptualRoughness * (2.0 -
/// perceptualRoughness)`, then `textureLod(
/// light_iblSpecular, r, lod)` at the world reflection vector, no transform;
/// `iblRoughnessOneLevel = ibl.getLevelCount() - 1` (`ColorPassDescriptorSet::
/// prepareAmbientLight`); `Ktx1Reader::createTexture` uploads each level's six faces
/// in file order (`setImage(.., level, pbd, FaceOffsets(size))`).
fn filament_sample(levels: &Levels, d: DVec3, r: f64) -> [f64; 3] {
    let one = (levels.len() - 1) as f64;
    gpu_sample(levels, d, one * r * (2.0 - r))
}

#[test]
fn filament_ktx1_parses_by_the_spec() {
    let k = parse(&target().join("filament_ibl.ktx"));
    // RGBA16F (the default --format): HALF_FLOAT, 2, RGBA, RGBA16F, RGBA.
    assert_eq!(k.gl, [0x140B, 2, 0x1908, 0x881A, 0x1908]);
    assert_eq!(k.faces, 6);
    let contract = ktx_levels(&bakes().join("filament/specular.ktx2"));
    assert_eq!(
        k.levels, contract,
        "texel for texel the contract's Filament chain"
    );
    assert!(k.kv.contains_key("sh") && k.kv.contains_key("KTXwriter"));
    let sky = parse(&target().join("filament_skybox.ktx"));
    assert_eq!(sky.levels, contract[..1]);
}

#[test]
fn filament_samples_the_contract() {
    let k = parse(&target().join("filament_ibl.ktx"));
    let contract = ktx_levels(&bakes().join("filament/specular.ktx2"));
    let err = worst(
        |d, r| filament_sample(&k.levels, d, r),
        |d, r| contract_at(&contract, RoughnessMapping::Filament, d, r),
    );
    assert!(err < 1e-9, "Filament lookup against the contract: {err}");
    // cmgen's default x mirror applied to a world-frame cube would show it mirrored.
    let mirrored = worst(
        |d, r| filament_sample(&engine_mirror_x(&k.levels), d, r),
        |d, r| contract_at(&contract, RoughnessMapping::Filament, d, r),
    );
    assert!(mirrored > 0.2, "a mirrored cube passes: {mirrored}");
    let linear = ktx_levels(&bakes().join("linear/specular.ktx2"));
    let lin = worst(
        |d, r| filament_sample(&linear, d, r),
        |d, r| contract_at(&contract, RoughnessMapping::Filament, d, r),
    );
    assert!(
        lin > 0.02,
        "the linear chain passes Filament's mapping: {lin}"
    );
}

/// Filament's irradiance (`light_indirect.fs`): `Irradiance_SphericalHarmonics(n) =
/// max(iblSH[0] + iblSH[1] * (n.y) + iblSH[2] * (n.z) + iblSH[3] * (n.x) + iblSH[4] *
/// (n.y * n.x) + iblSH[5] * (n.y * n.z) + iblSH[6] * (3.0 * n.z * n.z - 1.0) +
/// iblSH[7] * (n.z * n.x) + iblSH[8] * (n.x * n.x - n.y * n.y), 0.0)`, used as `Fd =
/// pixel.diffuseColor * diffuseIrradiance * (1.0 - E) * diffuseBRDF` ("Fd_Lambert() is
/// baked in the SH"): the radiance of a white Lambertian surface, the contract's I(n).
fn filament_irradiance(sh: &[[f64; 3]; 9], n: DVec3) -> [f64; 3] {
    let p = [
        1.0,
        n.y,
        n.z,
        n.x,
        n.y * n.x,
        n.y * n.z,
        3.0 * n.z * n.z - 1.0,
        n.z * n.x,
        n.x * n.x - n.y * n.y,
    ];
    std::array::from_fn(|c| (0..9).map(|k| sh[k][c] * p[k]).sum::<f64>().max(0.0))
}

/// `Ktx1Bundle::getSphericalHarmonics`: 27 floats by `strtof`, whitespace-separated.
fn floats(text: &str) -> [[f64; 3]; 9] {
    let v: Vec<f64> = text
        .split(|c: char| c.is_whitespace() || c == '\0')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(v.len(), 27, "{text}");
    std::array::from_fn(|k| std::array::from_fn(|c| v[3 * k + c]))
}

#[test]
fn filament_sh_gives_the_contract_irradiance() {
    let k = parse(&target().join("filament_ibl.ktx"));
    let sh = floats(std::str::from_utf8(&k.kv["sh"]).unwrap());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(bakes().join("filament/sh9.json")).unwrap()).unwrap();
    let c: [[f64; 3]; 9] = std::array::from_fn(|i| {
        std::array::from_fn(|ch| json["coefficients"][i][ch].as_f64().unwrap())
    });
    // sh.txt (cmgen's `outputSh` with --sh-shader): "(r, g, b); // L00, irradiance, ...".
    let txt = std::fs::read_to_string(target().join("sh.txt")).unwrap();
    assert_eq!(txt.lines().count(), 9);
    assert!(txt
        .lines()
        .next()
        .unwrap()
        .ends_with("// L00, irradiance, pre-scaled base"));
    let from_txt = floats(
        &txt.lines()
            .map(|l| {
                l.split("//")
                    .next()
                    .unwrap()
                    .replace(['(', ')', ',', ';'], " ")
            })
            .collect::<Vec<_>>()
            .join(" "),
    );
    let irr = ktx_levels(&bakes().join("filament/irradiance.ktx2"));
    let mut cube_err: f64 = 0.0;
    for (d, _) in super::cases().step_by(11) {
        let want = iblbake::math::sh::sh9_eval(&c, d);
        let scale = want.iter().fold(1e-3_f64, |a, v| a.max(v.abs()));
        for (src, tol) in [(&sh, 1e-6), (&from_txt, 1e-9)] {
            let got = filament_irradiance(src, d);
            for ch in 0..3 {
                assert!(
                    (got[ch] - want[ch].max(0.0)).abs() < tol * scale,
                    "SH at {d}: {got:?} != {want:?}"
                );
            }
        }
        // And it is the irradiance cube's quantity (I(n), not E(n) or I(n)/pi): the SH
        // fit of the cosine-convolved probe is far closer to the cube than a factor pi.
        let cube = gpu_sample(&irr, d, 0.0);
        let got = filament_irradiance(&sh, d);
        for ch in 0..3 {
            cube_err = cube_err.max((got[ch] - cube[ch]).abs() / scale);
        }
    }
    assert!(
        cube_err < 0.3,
        "Filament SH against the irradiance cube: {cube_err}"
    );
}

//! The X3DOM target against the contract (see the parent module).

use super::*;

/// A DDS cube as X3DOM 1.8.3 uploads it, read with the `ddsfile` crate (an independent
/// parser): `DDSLoader` reads FourCC "q" (113) as RGBA16F, then per face in the order
/// of the DDSCAPS2_CUBEMAP_POSITIVEX.. bits (`targets.push(34069)` ... `34074`, i.e.
/// TEXTURE_CUBE_MAP_POSITIVE_X..NEGATIVE_Z) every mip, uploaded with `texImage2D`
/// rows as stored (`tryDDSLoading`).
fn x3dom_cube(path: &Path) -> Levels {
    let dds = ddsfile::Dds::read(std::fs::File::open(path).unwrap()).unwrap();
    let pf = &dds.header.spf;
    assert_eq!(
        pf.fourcc.as_ref().map(|f| f.0),
        Some(113),
        "{}: FourCC",
        path.display()
    );
    assert!(dds.header10.is_none(), "X3DOM 1.8.3 reads no DX10 header");
    let caps2 = dds.header.caps2.bits();
    assert_eq!(caps2 & 0xFE00, 0xFE00, "every cube face");
    let n0 = dds.header.width as usize;
    let mips = dds.header.mip_map_count.unwrap_or(1) as usize;
    let f16 = |b: &[u8]| f64::from(half::f16::from_le_bytes([b[0], b[1]]).to_f32());
    let mut levels: Levels = (0..mips)
        .map(|m| vec![[0.0; 3]; 6 * (n0 >> m).max(1).pow(2)])
        .collect();
    let mut at = 0;
    for face in 0..6 {
        for (m, level) in levels.iter_mut().enumerate() {
            let n = (n0 >> m).max(1);
            for k in 0..n * n {
                let t = &dds.data[at + 8 * k..at + 8 * k + 8];
                level[face * n * n + k] = [f16(&t[0..2]), f16(&t[2..4]), f16(&t[4..6])];
            }
            at += 8 * n * n;
        }
    }
    assert_eq!(at, dds.data.len());
    levels
}

/// X3DOM 1.8.3's PBR fragment shader (`x3dom.js`, the `PHYSICALENVLIGHT` branch):
/// `vec3 N = (mat_vi * vec4(normal, 0.0)).rgb; vec3 R = normalize(reflect(-V, N));
/// float roughness = 1.0 - _shininess; float lod = roughness * 6.0;
/// specular = textureCubeLodEXT(specularEnvironmentMap, R, lod).rgb;` (world R).
fn x3dom_sample(levels: &Levels, d: DVec3, r: f64) -> [f64; 3] {
    gpu_sample(levels, d, r * 6.0)
}

#[test]
fn x3dom_samples_the_contract() {
    let dir = bakes();
    let x = dir.join("x3dom");
    let spec = x3dom_cube(&x.join("specular.dds"));
    assert_eq!(spec.len(), 7);
    let contract = ktx_levels(&dir.join("x3dom-contract/specular.ktx2"));
    let err = worst(
        |d, r| x3dom_sample(&spec, d, r),
        |d, r| contract_at(&contract, RoughnessMapping::Linear, d, r),
    );
    assert!(err < 1e-9, "X3DOM lookup against the contract: {err}");
    // The contract's default chain (64 -> 16, three levels) through X3DOM's lookup
    // reaches r = 1 at r = 1/3: it must fail.
    let short = ktx_levels(&dir.join("x3dom-short/specular.ktx2"));
    let bad = worst(
        |d, r| x3dom_sample(&short, d, r),
        |d, r| contract_at(&short, RoughnessMapping::Linear, d, r),
    );
    assert!(
        bad > 0.02,
        "a three-level chain passes X3DOM's lookup: {bad}"
    );
    // Diffuse: `diffuse = textureCube(diffuseEnvironmentMap, N).rgb` is the contract's
    // irradiance cube, texel for texel.
    let diffuse = x3dom_cube(&x.join("diffuse.dds"));
    let irr = ktx_levels(&dir.join("x3dom-contract/irradiance.ktx2"));
    assert_eq!(diffuse, irr);
    let doc = std::fs::read_to_string(x.join("ibl.x3d")).unwrap();
    let xml = roxmltree::Document::parse(&doc).unwrap();
    let light = xml
        .descendants()
        .find(|n| n.has_tag_name("PhysicalEnvironmentLight"))
        .unwrap();
    assert_eq!(light.attribute("diffuse"), Some("diffuse.dds"));
    assert_eq!(light.attribute("specular"), Some("specular.dds"));
    // Too small a chain for X3DOM's seven levels is refused before any work.
    let out = iblbake(
        &[
            "bake", "x.hdr", "-o", "out", "--target", "x3dom", "--size", "32",
        ],
        Path::new(env!("CARGO_MANIFEST_DIR")),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x3dom target needs at least 64"));
}

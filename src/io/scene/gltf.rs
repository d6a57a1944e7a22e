//! glTF materials from the JSON itself (serde_json, so missing buffers do not matter):
//! glTF 2.0 (`materials` an array, core metallic-roughness plus the `KHR_materials_*`
//! extensions) and the paper's glTF 1.0 form (`materials` an object, the
//! `XYZ_materials_pbr` extension's `values`: albedo / metallic / roughness, each a
//! scalar or a texture id; `../shared/paper.md`, section 6.1).

use super::{
    bad, channel_range, file_channel_range, Channel, Feature, Range, Scene, SceneMaterial,
};
use crate::Result;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;

/// The JSON and BIN chunks of a GLB container (glTF 2.0, "Binary glTF Layout").
pub(super) fn glb_chunks<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let u32_at = |o: usize| -> Option<u32> {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let version = u32_at(4).ok_or_else(|| bad(path, "GLB header cut short at byte 4"))?;
    if version != 2 {
        return Err(bad(
            path,
            format!("GLB version {version} at byte 4 (only 2 is read)"),
        ));
    }
    let mut json = None;
    let mut bin = None;
    let mut at = 12usize;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err(bad(
                path,
                format!("GLB chunk header cut short at byte {at}"),
            ));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                bad(
                    path,
                    format!("GLB chunk at byte {at} claims {len} bytes past the end of the file"),
                )
            })?;
        match kind {
            0x4E4F_534A if json.is_none() => json = Some(&bytes[start..end]),
            0x004E_4942 if bin.is_none() => bin = Some(&bytes[start..end]),
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or_else(|| bad(path, "GLB has no JSON chunk (at byte 12)"))?;
    Ok((json, bin))
}

/// What the material parsers need besides the material.
struct Ctx<'a> {
    doc: &'a Value,
    dir: &'a Path,
    bin: Option<&'a [u8]>,
}

/// Reads the used materials of a glTF document (2.0, or the paper's 1.0 form).
pub(super) fn read(
    path: &Path,
    dir: &Path,
    json: &[u8],
    bin: Option<&[u8]>,
    glb: bool,
    scene: &mut Scene,
) -> Result<()> {
    let doc: Value = serde_json::from_slice(json).map_err(|e| {
        let inside = if glb {
            " (in the GLB's JSON chunk, which starts at byte 20)"
        } else {
            ""
        };
        bad(
            path,
            format!(
                "invalid JSON at line {} column {}{inside}: {e}",
                e.line(),
                e.column()
            ),
        )
    })?;
    let ctx = Ctx {
        doc: &doc,
        dir,
        bin,
    };
    let version = doc["asset"]["version"].as_str().unwrap_or("");
    if doc["materials"].is_object() || version.starts_with('1') {
        read_v1(&ctx, scene);
    } else {
        read_v2(&ctx, scene);
    }
    Ok(())
}

/// glTF 2.0: every material index some primitive names (a primitive without one uses
/// the spec's default material: metallic 1, roughness 1).
fn read_v2(ctx: &Ctx<'_>, scene: &mut Scene) {
    let mut used = BTreeSet::new();
    let mut default_used = false;
    for mesh in ctx.doc["meshes"].as_array().into_iter().flatten() {
        for prim in mesh["primitives"].as_array().into_iter().flatten() {
            match prim["material"].as_u64() {
                Some(i) => {
                    used.insert(i as usize);
                }
                None => default_used = true,
            }
        }
    }
    let materials = ctx.doc["materials"].as_array().cloned().unwrap_or_default();
    for i in used {
        match materials.get(i) {
            Some(m) => {
                let mat = material_v2(ctx, scene, m, i);
                scene.materials.push(mat);
            }
            None => {
                scene.warnings.push(format!(
                    "{}: a primitive names material {i}, which does not exist; taking the full range",
                    scene.path.display()
                ));
                let mut m = SceneMaterial::lit(format!("material {i}"), Range::FULL, Range::FULL);
                m.features
                    .push(Feature::Unknown(format!("missing material {i}")));
                scene.materials.push(m);
            }
        }
    }
    if default_used {
        scene.materials.push(SceneMaterial::lit(
            "default material".into(),
            Range::at(1.0),
            Range::at(1.0),
        ));
    }
}

/// Extensions of a material that change nothing the IBL bake provides.
const INERT: [&str; 3] = [
    "KHR_materials_emissive_strength",
    "KHR_materials_dispersion",
    "KHR_materials_variants",
];

fn num(v: &Value, default: f64) -> f64 {
    v.as_f64().unwrap_or(default)
}

/// factor x channel range of the texture that `info` (a textureInfo) names, or the
/// factor alone when there is none.
fn factored(
    ctx: &Ctx<'_>,
    scene: &mut Scene,
    info: &Value,
    factor: f64,
    channel: Channel,
    what: &str,
) -> Range {
    match info["index"].as_u64() {
        None => Range::at(factor),
        Some(t) => texture_range(ctx, scene, t as usize, channel, what).scaled(factor),
    }
}

/// The range of `channel` over glTF 2.0 texture `t`.
fn texture_range(
    ctx: &Ctx<'_>,
    scene: &mut Scene,
    t: usize,
    channel: Channel,
    what: &str,
) -> Range {
    let tex = &ctx.doc["textures"][t];
    let Some(source) = tex["source"].as_u64() else {
        scene.warnings.push(format!(
            "{}: {what}: texture {t} has no PNG/JPEG source; taking the full range 0-1",
            scene.path.display()
        ));
        return Range::FULL;
    };
    let image = &ctx.doc["images"][source as usize];
    if let Some(uri) = image["uri"].as_str() {
        return file_channel_range(scene, ctx.dir, uri, channel, what);
    }
    let bytes = image["bufferView"]
        .as_u64()
        .ok_or_else(|| format!("image {source} has neither uri nor bufferView"))
        .and_then(|bv| buffer_view(ctx, bv as usize));
    match bytes.and_then(|b| channel_range(&b, channel)) {
        Ok(r) => r,
        Err(why) => {
            scene.warnings.push(format!(
                "{}: {what}: image {source} unusable ({why}); taking the full range 0-1",
                scene.path.display()
            ));
            Range::FULL
        }
    }
}

/// The bytes of a buffer view (the GLB's BIN chunk or an external buffer file).
fn buffer_view(ctx: &Ctx<'_>, bv: usize) -> std::result::Result<Vec<u8>, String> {
    let view = &ctx.doc["bufferViews"][bv];
    let buffer = view["buffer"].as_u64().ok_or("bufferView without buffer")? as usize;
    let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let len = view["byteLength"]
        .as_u64()
        .ok_or("bufferView without byteLength")? as usize;
    let data: Vec<u8> = match ctx.doc["buffers"][buffer]["uri"].as_str() {
        None if buffer == 0 => ctx.bin.ok_or("no BIN chunk")?.to_vec(),
        None => return Err(format!("buffer {buffer} has no uri")),
        Some(uri) if uri.starts_with("data:") => super::data_uri(uri)?,
        Some(uri) => {
            let p = ctx.dir.join(super::percent_decode(uri));
            std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?
        }
    };
    data.get(offset..offset.saturating_add(len))
        .map(<[u8]>::to_vec)
        .ok_or_else(|| format!("bufferView {bv} runs past its buffer"))
}

/// One glTF 2.0 material.
fn material_v2(ctx: &Ctx<'_>, scene: &mut Scene, m: &Value, i: usize) -> SceneMaterial {
    let name = m["name"]
        .as_str()
        .map_or_else(|| format!("material {i}"), str::to_string);
    let what = |s: &str| format!("material {name:?} {s}");
    let exts = m["extensions"].as_object().cloned().unwrap_or_default();
    if exts.contains_key("KHR_materials_unlit") {
        let mut mat = SceneMaterial::lit(name, Range::at(1.0), Range::at(1.0));
        mat.features = vec![Feature::Unlit];
        return mat;
    }
    // Core: roughness in G, metallic in B of metallicRoughnessTexture, times the factors
    // (glTF 2.0 spec, "Metallic-Roughness Material"); defaults 1 and 1.
    let pbr = &m["pbrMetallicRoughness"];
    let rf = num(&pbr["roughnessFactor"], 1.0);
    let mf = num(&pbr["metallicFactor"], 1.0);
    let tex = &pbr["metallicRoughnessTexture"];
    let roughness = factored(ctx, scene, tex, rf, Channel::G, &what("roughness"));
    let metallic = factored(ctx, scene, tex, mf, Channel::B, &what("metallic"));
    let mut mat = SceneMaterial::lit(name.clone(), roughness, metallic);
    for (ext, v) in &exts {
        match ext.as_str() {
            "KHR_materials_clearcoat" => {
                // The coat is clearcoatFactor x clearcoatTexture.r (default 0): off at 0.
                if num(&v["clearcoatFactor"], 0.0) > 0.0 {
                    mat.features.push(Feature::Clearcoat);
                    let f = num(&v["clearcoatRoughnessFactor"], 0.0);
                    mat.coat_roughness = Some(factored(
                        ctx,
                        scene,
                        &v["clearcoatRoughnessTexture"],
                        f,
                        Channel::G,
                        &what("clearcoat roughness"),
                    ));
                }
            }
            "KHR_materials_sheen" => {
                // Sheen colour is sheenColorFactor x texture (default 0: off); its
                // roughness is sheenRoughnessFactor x sheenRoughnessTexture.a.
                let on = v["sheenColorFactor"]
                    .as_array()
                    .is_some_and(|c| c.iter().any(|x| x.as_f64().unwrap_or(0.0) > 0.0));
                if on {
                    mat.features.push(Feature::Sheen);
                    let f = num(&v["sheenRoughnessFactor"], 0.0);
                    mat.sheen_roughness = Some(factored(
                        ctx,
                        scene,
                        &v["sheenRoughnessTexture"],
                        f,
                        Channel::A,
                        &what("sheen roughness"),
                    ));
                }
            }
            "KHR_materials_anisotropy" => mat.features.push(Feature::Anisotropy),
            "KHR_materials_transmission" => mat.features.push(Feature::Transmission),
            "KHR_materials_volume" => mat.features.push(Feature::Volume),
            "KHR_materials_iridescence" => mat.features.push(Feature::Iridescence),
            "KHR_materials_specular" => mat.features.push(Feature::Specular),
            "KHR_materials_ior" => mat.features.push(Feature::Ior),
            "KHR_materials_diffuse_transmission" => {
                mat.features.push(Feature::DiffuseTransmission);
            }
            e if INERT.contains(&e) => {}
            e => {
                scene.warnings.push(format!(
                    "{}: material {name:?} uses unknown extension {e}; taking its full roughness and metallic range",
                    scene.path.display()
                ));
                mat.features.push(Feature::Unknown(e.to_string()));
                mat.roughness = Range::FULL;
                mat.metallic = Range::FULL;
            }
        }
    }
    mat.features.sort();
    mat
}

/// The paper's glTF 1.0 form: materials, meshes, textures and images are objects keyed
/// by id; a mesh primitive names its material by id.
fn read_v1(ctx: &Ctx<'_>, scene: &mut Scene) {
    let mut used = BTreeSet::new();
    for mesh in ctx.doc["meshes"]
        .as_object()
        .into_iter()
        .flat_map(|m| m.values())
    {
        for prim in mesh["primitives"].as_array().into_iter().flatten() {
            if let Some(id) = prim["material"].as_str() {
                used.insert(id.to_string());
            }
        }
    }
    for id in used {
        let m = &ctx.doc["materials"][id.as_str()];
        let name = m["name"].as_str().unwrap_or(&id).to_string();
        let pbr = &m["extensions"]["XYZ_materials_pbr"];
        if !pbr.is_object() {
            scene.warnings.push(format!(
                "{}: material {id:?} has no XYZ_materials_pbr (glTF 1.0 techniques are not read); taking the full range",
                scene.path.display()
            ));
            let mut mat = SceneMaterial::lit(name, Range::FULL, Range::FULL);
            mat.features
                .push(Feature::Unknown("glTF 1.0 technique".into()));
            scene.materials.push(mat);
            continue;
        }
        let values = &pbr["values"];
        let mut value = |key: &str| -> Range {
            let what = format!("material {id:?} {key}");
            match &values[key] {
                Value::Number(n) => Range::at(n.as_f64().unwrap_or(0.0)),
                Value::String(tex) => {
                    let uri = ctx.doc["textures"][tex.as_str()]["source"]
                        .as_str()
                        .and_then(|img| ctx.doc["images"][img]["uri"].as_str());
                    match uri {
                        // A dedicated map: its first channel.
                        Some(uri) => file_channel_range(scene, ctx.dir, uri, Channel::R, &what),
                        None => {
                            scene.warnings.push(format!(
                                "{}: {what}: texture {tex:?} or its image is missing; taking the full range 0-1",
                                scene.path.display()
                            ));
                            Range::FULL
                        }
                    }
                }
                _ => {
                    scene.warnings.push(format!(
                        "{}: {what}: no value; taking the full range 0-1",
                        scene.path.display()
                    ));
                    Range::FULL
                }
            }
        };
        let roughness = value("roughness");
        let metallic = value("metallic");
        scene
            .materials
            .push(SceneMaterial::lit(name, roughness, metallic));
    }
}

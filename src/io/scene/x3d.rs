//! X3D materials (roxmltree): the paper's `PhysicalMaterial` (`roughnessFactor`,
//! `metallicFactor`, `roughnessMap`, `metallicMap` as `ImageTexture` children by
//! `containerField`; `../shared/paper.md`, section 6.2), and X3D 4.0's
//! `PhysicalMaterial` (`roughness`, `metallic`, `metallicRoughnessTexture`: G and B).
//! Only materials inside a `Shape`'s `Appearance` count; `USE` resolves to its `DEF`.

use super::{bad, file_channel_range, Channel, Feature, Range, Scene, SceneMaterial};
use crate::Result;
use roxmltree::{Document, Node};
use std::path::Path;

/// Reads the used materials of an X3D (XML encoding) scene.
pub(super) fn read(path: &Path, dir: &Path, bytes: &[u8], scene: &mut Scene) -> Result<()> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        bad(
            path,
            format!("invalid XML: not UTF-8 at byte {}", e.valid_up_to()),
        )
    })?;
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, opts).map_err(|e| {
        let p = e.pos();
        bad(
            path,
            format!("invalid XML at line {} column {}: {e}", p.row, p.col),
        )
    })?;
    let def = |name: &str| {
        doc.descendants()
            .find(|n| n.is_element() && n.attribute("DEF") == Some(name))
    };
    let mut count = 0usize;
    for shape in doc.descendants().filter(|n| n.has_tag_name("Shape")) {
        count += 1;
        let appearance = shape.children().find(|n| n.has_tag_name("Appearance"));
        let appearance = match appearance.and_then(|a| a.attribute("USE")) {
            Some(u) => def(u),
            None => appearance,
        };
        let Some(appearance) = appearance else {
            // No appearance: X3D draws the shape unlit.
            let mut m =
                SceneMaterial::lit(format!("shape {count}"), Range::at(1.0), Range::at(1.0));
            m.features = vec![Feature::Unlit];
            scene.materials.push(m);
            continue;
        };
        let node = appearance
            .children()
            .find(|n| n.has_tag_name("PhysicalMaterial") || n.has_tag_name("Material"));
        let node = match node.and_then(|n| n.attribute("USE")) {
            Some(u) => def(u),
            None => node,
        };
        let name = node
            .and_then(|n| n.attribute("DEF"))
            .map_or_else(|| format!("shape {count}"), str::to_string);
        // A material reached twice by USE counts once.
        if node.is_some_and(|n| n.attribute("DEF").is_some())
            && scene.materials.iter().any(|m| m.name == name)
        {
            continue;
        }
        let mat = match node {
            None => {
                let mut m = SceneMaterial::lit(name, Range::at(1.0), Range::at(1.0));
                m.features = vec![Feature::Unlit];
                m
            }
            Some(n) if n.has_tag_name("Material") => {
                scene.warnings.push(format!(
                    "{}: shape {count} uses a Phong Material, not a PhysicalMaterial; taking the full range",
                    path.display()
                ));
                let mut m = SceneMaterial::lit(name, Range::FULL, Range::FULL);
                m.features.push(Feature::Unknown("Material".into()));
                m
            }
            Some(n) => physical(scene, dir, n, name),
        };
        scene.materials.push(mat);
    }
    Ok(())
}

/// The first URL of an `ImageTexture`'s `url` field (`"a.png" "b.png"` or `a.png`).
fn first_url(n: Node<'_, '_>) -> Option<String> {
    let u = n.attribute("url")?.trim();
    let first = if let Some(rest) = u.strip_prefix('"') {
        rest.split('"').next().unwrap_or("")
    } else {
        u.split_whitespace().next().unwrap_or("")
    };
    (!first.is_empty()).then(|| first.to_string())
}

fn physical(scene: &mut Scene, dir: &Path, n: Node<'_, '_>, name: String) -> SceneMaterial {
    let map = |field: &str| {
        n.children()
            .find(|c| c.is_element() && c.attribute("containerField") == Some(field))
    };
    let factor = |keys: &[&str]| {
        keys.iter()
            .find_map(|k| n.attribute(*k))
            .map(|v| v.trim().trim_end_matches(',').parse::<f64>())
    };
    let range = |scene: &mut Scene, keys: &[&str], maps: &[(&str, Channel)], what: &str| {
        let f = match factor(keys) {
            Some(Ok(v)) => Some(v),
            Some(Err(_)) => {
                scene.warnings.push(format!(
                    "{}: material {name:?}: {what} is not a number; taking the full range 0-1",
                    scene.path.display()
                ));
                return Range::FULL;
            }
            None => None,
        };
        let tex = maps
            .iter()
            .find_map(|(field, ch)| map(field).map(|t| (t, *ch)));
        match (f, tex) {
            (f, Some((t, ch))) => {
                let w = format!("material {name:?} {what}");
                let r = match first_url(t) {
                    Some(url) => file_channel_range(scene, dir, &url, ch, &w, None),
                    None => {
                        scene.warnings.push(format!(
                            "{}: {w}: texture without url; taking the full range 0-1",
                            scene.path.display()
                        ));
                        Range::FULL
                    }
                };
                r.scaled(f.unwrap_or(1.0))
            }
            (Some(f), None) => Range::at(f),
            (None, None) => {
                scene.warnings.push(format!(
                    "{}: material {name:?} gives no {what}; taking the full range 0-1",
                    scene.path.display()
                ));
                Range::FULL
            }
        }
    };
    let roughness = range(
        scene,
        &["roughnessFactor", "roughness"],
        &[
            ("roughnessMap", Channel::R),
            ("metallicRoughnessTexture", Channel::G),
        ],
        "roughness",
    );
    let metallic = range(
        scene,
        &["metallicFactor", "metallic"],
        &[
            ("metallicMap", Channel::R),
            ("metallicRoughnessTexture", Channel::B),
        ],
        "metallic",
    );
    SceneMaterial::lit(name.clone(), roughness, metallic)
}

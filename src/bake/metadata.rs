//! The key-value metadata every output carries (contract, "Metadata every output
//! carries"). Keys outside the reserved `KTX` prefix are namespaced `iblbake.`.

use crate::plan::lut::LutPlan;
use std::collections::BTreeMap;

/// Metadata of a LUT file: producer, quantity, variant, axes, channel meanings and the
/// settings that produced it.
#[must_use]
pub fn lut_metadata(plan: &LutPlan, format_name: &str) -> BTreeMap<String, String> {
    let (r, g) = plan.variant.channels();
    let mut m = BTreeMap::new();
    m.insert("KTXwriter".into(), crate::PRODUCER.into());
    m.insert("iblbake.quantity".into(), "brdf-lut".into());
    m.insert("iblbake.lut.variant".into(), plan.variant.name().into());
    m.insert(
        "iblbake.lut.geometry".into(),
        plan.variant.geometry().into(),
    );
    m.insert(
        "iblbake.lut.axes".into(),
        format!("x: NdotV = (i + 0.5) / {}; y: perceptual roughness r = (j + 0.5) / {}, alpha = r^2; row 0 first", plan.width, plan.height),
    );
    m.insert("iblbake.lut.channels".into(), format!("R: {r}; G: {g}"));
    m.insert(
        "iblbake.settings".into(),
        format!(
            "lut variant={} size={}x{} format={} samples={} (tent-transformed Fibonacci lattice per horizon segment)",
            plan.variant.name(),
            plan.width,
            plan.height,
            format_name,
            plan.lattice.len()
        ),
    );
    m
}

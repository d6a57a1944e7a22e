//! 16-bit PNG writer for LUTs: R = first channel, G = second, B = 0, each quantised as
//! round(v * 65535). Metadata goes into tEXt chunks. Never 8-bit.

use crate::{Error, Result};

/// Encodes a two-channel LUT (values in [0, 1], row 0 first) as 16-bit RGB PNG.
///
/// # Errors
/// [`Error::Encode`] if a value lies outside [0, 1] (PNG cannot hold it) or the
/// encoder fails.
pub fn encode_rg16(
    width: u32,
    height: u32,
    texels: &[[f32; 2]],
    text: &[(String, String)],
) -> Result<Vec<u8>> {
    let rgb: Vec<[f32; 3]> = texels.iter().map(|t| [t[0], t[1], 0.0]).collect();
    encode_rgb16(width, height, &rgb, text)
}

/// Encodes three channels (values in [0, 1], row 0 first) as 16-bit RGB PNG (the
/// Sample Viewer's Charlie LUT layout puts its value in B).
///
/// # Errors
/// As [`encode_rg16`].
pub fn encode_rgb16(
    width: u32,
    height: u32,
    texels: &[[f32; 3]],
    text: &[(String, String)],
) -> Result<Vec<u8>> {
    if let Some(v) = texels.iter().flatten().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(Error::encode(
            "PNG",
            format!("value {v} is outside [0, 1], which 16-bit PNG cannot hold; write .ktx2 or .exr instead"),
        ));
    }
    let mut data = Vec::with_capacity(texels.len() * 6);
    for t in texels {
        for &v in t {
            let q = (f64::from(v) * 65535.0).round() as u16;
            data.extend_from_slice(&q.to_be_bytes());
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Sixteen);
        for (k, v) in text {
            enc.add_text_chunk(k.clone(), v.clone())
                .map_err(|e| Error::encode("PNG", e.to_string()))?;
        }
        let mut w = enc
            .write_header()
            .map_err(|e| Error::encode("PNG", e.to_string()))?;
        w.write_image_data(&data)
            .map_err(|e| Error::encode("PNG", e.to_string()))?;
        w.finish()
            .map_err(|e| Error::encode("PNG", e.to_string()))?;
    }
    Ok(out)
}

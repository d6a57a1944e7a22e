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
    if let Some(v) = texels.iter().flatten().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(Error::encode(
            "PNG",
            format!("value {v} is outside [0, 1], which 16-bit PNG cannot hold; write .ktx2 or .exr instead"),
        ));
    }
    let mut data = Vec::with_capacity(texels.len() * 6);
    for t in texels {
        for v in [t[0], t[1], 0.0] {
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

/// Encodes an 8-bit RGB image (row 0 first; `rgb.len() == 3 w h`) as PNG, with an sRGB
/// chunk (the preview's output colour space).
///
/// # Errors
/// [`Error::Encode`] if the size does not match or the encoder fails.
pub fn encode_rgb8(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    if rgb.len() != 3 * width as usize * height as usize {
        return Err(Error::encode("PNG", "pixel count does not match the size"));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut w = enc
            .write_header()
            .map_err(|e| Error::encode("PNG", e.to_string()))?;
        w.write_image_data(rgb)
            .map_err(|e| Error::encode("PNG", e.to_string()))?;
    }
    Ok(out)
}

/// Decodes an 8-bit RGB or RGBA PNG (a screenshot) to RGB, row 0 first.
///
/// # Errors
/// [`Error::Decode`] if it is not an 8-bit RGB(A) PNG.
pub fn decode_rgb8(path: &std::path::Path, bytes: &[u8]) -> Result<(u32, u32, Vec<u8>)> {
    let bad = |reason: String| Error::Decode {
        path: path.to_path_buf(),
        format: "PNG",
        reason,
    };
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::IDENTITY);
    let mut r = dec.read_info().map_err(|e| bad(e.to_string()))?;
    let (w, h, ct, bd) = {
        let i = r.info();
        (i.width, i.height, i.color_type, i.bit_depth)
    };
    let channels = match (ct, bd) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
        (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
        _ => return Err(bad(format!("{ct:?} {bd:?} (expected 8-bit RGB or RGBA)"))),
    };
    let mut buf = vec![0; r.output_buffer_size().unwrap_or(0)];
    r.next_frame(&mut buf).map_err(|e| bad(e.to_string()))?;
    let rgb = buf
        .chunks_exact(channels)
        .take(w as usize * h as usize)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok((w, h, rgb))
}

/// Decodes a LUT written by [`encode_rg16`]: (width, height, (R, G) per texel in [0, 1]).
///
/// # Errors
/// [`Error::Decode`] if it is not a 16-bit RGB PNG.
pub fn decode_rg16(path: &std::path::Path, bytes: &[u8]) -> Result<(u32, u32, Vec<[f32; 2]>)> {
    let bad = |reason: String| Error::Decode {
        path: path.to_path_buf(),
        format: "PNG",
        reason,
    };
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::IDENTITY);
    let mut r = dec.read_info().map_err(|e| bad(e.to_string()))?;
    let (w, h, ct, bd) = {
        let i = r.info();
        (i.width, i.height, i.color_type, i.bit_depth)
    };
    if ct != png::ColorType::Rgb || bd != png::BitDepth::Sixteen {
        return Err(bad("a LUT PNG is 16-bit RGB (R = A, G = B)".into()));
    }
    let mut buf = vec![0; r.output_buffer_size().unwrap_or(0)];
    r.next_frame(&mut buf).map_err(|e| bad(e.to_string()))?;
    let t = buf
        .chunks_exact(6)
        .take(w as usize * h as usize)
        .map(|c| {
            let q = |k: usize| f32::from(u16::from_be_bytes([c[k], c[k + 1]])) / 65535.0;
            [q(0), q(2)]
        })
        .collect();
    Ok((w, h, t))
}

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
    write_png(
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Sixteen,
        &data,
        text,
        false,
    )
}

/// The one PNG writer behind every encoder here: `data` already in `color` / `depth`
/// layout (row 0 first), `text` as tEXt chunks, an sRGB chunk if `srgb`.
fn write_png(
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
    text: &[(String, String)],
    srgb: bool,
) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| Error::encode("PNG", e.to_string());
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        if srgb {
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        for (k, v) in text {
            enc.add_text_chunk(k.clone(), v.clone()).map_err(err)?;
        }
        let mut w = enc.write_header().map_err(err)?;
        w.write_image_data(data).map_err(err)?;
        w.finish().map_err(err)?;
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
    write_png(
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        rgb,
        &[],
        true,
    )
}

/// Encodes a two-channel LUT (values in [0, 1], row 0 first) as 8-bit RGB PNG, each
/// channel round(v * 255), B = 0.
///
/// # Errors
/// [`Error::Encode`] if a value lies outside [0, 1] or the encoder fails.
pub fn encode_rg8(width: u32, height: u32, texels: &[[f32; 2]]) -> Result<Vec<u8>> {
    let rgb: Vec<[f32; 3]> = texels.iter().map(|t| [t[0], t[1], 0.0]).collect();
    encode_lut_rgb8(width, height, &rgb)
}

/// Encodes a LUT's RGB texels (values in [0, 1], row 0 first) as 8-bit RGB PNG, each
/// channel round(v * 255), no colour-space chunk (linear data).
///
/// # Errors
/// [`Error::Encode`] if a value lies outside [0, 1] or the encoder fails.
pub fn encode_lut_rgb8(width: u32, height: u32, texels: &[[f32; 3]]) -> Result<Vec<u8>> {
    if let Some(v) = texels.iter().flatten().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(Error::encode("PNG", format!("value {v} is outside [0, 1]")));
    }
    let data: Vec<u8> = texels
        .iter()
        .flat_map(|t| t.map(|v| (f64::from(v) * 255.0).round() as u8))
        .collect();
    write_png(
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &data,
        &[],
        false,
    )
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

/// Babylon.js's RGBD range: `toRGBD` (`Shaders/ShadersInclude/helperFunctions`,
/// `rgbdMaxRange = 255.`): values up to 255 are representable.
pub const RGBD_MAX: f32 = 255.0;

/// Babylon.js's gamma (`LinearEncodePowerApprox = 2.2`; its RGBD decode post-process
/// runs without `USE_EXACT_SRGB_CONVERSIONS`, the engine default
/// `useExactSrgbConversions = false`, so `toLinearSpace(c) = pow(c, 2.2)`).
const RGBD_GAMMA: f64 = 2.2;

/// One texel as Babylon.js encodes RGBD (`toRGBD`): D = max(255 / max(r, g, b), 1),
/// D = saturate(floor(D) / 255); rgb = saturate((c D)^(1 / 2.2)); alpha = D, each
/// then stored as round(255 v). Returns the bytes and whether a channel exceeded
/// [`RGBD_MAX`] (clamped). Negative values are clamped to 0.
#[must_use]
pub fn rgbd_encode(c: [f32; 3]) -> ([u8; 4], bool) {
    let c = c.map(|v| f64::from(v.max(0.0)));
    let max = c[0].max(c[1]).max(c[2]).max(1e-7); // maxEps
    let d = (f64::from(RGBD_MAX) / max).max(1.0).floor().min(255.0);
    let clamped = max > f64::from(RGBD_MAX);
    let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let rgb = c.map(|v| q((v * d / 255.0).powf(1.0 / RGBD_GAMMA)));
    ([rgb[0], rgb[1], rgb[2], d as u8], clamped)
}

/// One texel as Babylon.js decodes RGBD (`fromRGBD`): rgb = pow(rgb, 2.2) / a.
#[must_use]
pub fn rgbd_decode(p: [u8; 4]) -> [f32; 3] {
    let a = f64::from(p[3].max(1)) / 255.0;
    std::array::from_fn(|k| ((f64::from(p[k]) / 255.0).powf(RGBD_GAMMA) / a) as f32)
}

/// Encodes `size` x `size` linear RGB texels (row 0 first) as an 8-bit RGBA PNG in
/// RGBD. Returns the bytes and how many texels exceeded [`RGBD_MAX`].
///
/// # Errors
/// [`Error::Encode`] if the encoder fails.
pub fn encode_rgbd(size: u32, rows: impl Iterator<Item = [f32; 3]>) -> Result<(Vec<u8>, u64)> {
    let mut data = Vec::with_capacity((size * size * 4) as usize);
    let mut clamped = 0;
    for t in rows {
        let (p, c) = rgbd_encode(t);
        clamped += u64::from(c);
        data.extend_from_slice(&p);
    }
    let out = write_png(
        size,
        size,
        png::ColorType::Rgba,
        png::BitDepth::Eight,
        &data,
        &[],
        false,
    )?;
    Ok((out, clamped))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// decode(encode(x)) is x within RGBD's 8-bit quantisation: half a step of the
    /// gamma-encoded channel at the chosen D (plus the f32 rounding).
    #[test]
    fn rgbd_round_trip_within_quantisation() {
        let mut worst = 0.0f64;
        for k in 0..20_000u32 {
            // Values from 1e-4 to 300 (log-spaced), three channels apart.
            let v = |s: u32| {
                10f32.powf(-4.0 + 6.5 * ((k * 7919 + s * 104_729) % 20_000) as f32 / 20_000.0)
            };
            let c = [v(0), v(1), v(2)];
            let (p, clamped) = rgbd_encode(c);
            let back = rgbd_decode(p);
            assert_eq!(clamped, c.iter().any(|&x| x > RGBD_MAX));
            let d = f64::from(p[3]) / 255.0;
            for ch in 0..3 {
                let x = f64::from(c[ch]).min(f64::from(RGBD_MAX));
                let g = (x * d).powf(1.0 / RGBD_GAMMA).min(1.0);
                // The largest linear error of half a gamma step around g, divided by D.
                let hi = (g + 0.5 / 255.0).min(1.0).powf(RGBD_GAMMA);
                let lo = (g - 0.5 / 255.0).max(0.0).powf(RGBD_GAMMA);
                let bound = (hi - x * d).abs().max((x * d - lo).abs()) / d + 1e-6 * x;
                let err = (f64::from(back[ch]) - x).abs();
                assert!(err <= bound, "{c:?} ch {ch}: {err} > {bound} ({p:?})");
                // The brightest channel of a texel >= 1 (D brings it to 128..255).
                let max = c.iter().fold(0.0f32, |a, &b| a.max(b));
                if c[ch] == max && (1.0..=RGBD_MAX).contains(&max) {
                    worst = worst.max(err / x);
                }
            }
        }
        // ... keeps 2.2 * 0.5 / 255 / g relative, g >= (128 / 255)^(1 / 2.2): 0.6 %.
        assert!(worst > 0.0 && worst < 0.006, "{worst}");
        assert_eq!(rgbd_encode([0.0; 3]).0, [0, 0, 0, 255]);
        assert_eq!(rgbd_encode([1.0, 0.5, 0.0]).0[3], 255);
        assert_eq!(rgbd_encode([2.0, 0.0, 0.0]).0[3], 127);
    }
}

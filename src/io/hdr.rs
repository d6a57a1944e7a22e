//! Radiance RGBE (`.hdr`, `.pic`) reader: flat and new-style RLE scanlines (old-style
//! RLE is rejected with a message).
//!
//! RGBE rounding convention: a texel (r, g, b, e) with e > 0 decodes to
//! c * 2^(e - 136) (Greg Ward's original `rgbe.c`, as used by OpenImageIO, stb_image and
//! image-rs), not Radiance's (c + 0.5) * 2^(e - 136); e = 0 is black. This reproduces
//! OpenImageIO's pixels bit for bit.

use crate::texture::Equirect;
use crate::{Error, Result};
use std::path::Path;

const FORMAT: &str = "Radiance HDR";

/// Decodes a Radiance file already read into memory; `path` names it in errors.
///
/// # Errors
/// [`Error::Decode`] for a bad header, an unsupported orientation, a truncated or
/// corrupt scanline.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Equirect> {
    let err = |reason: String| Error::Decode {
        path: path.to_path_buf(),
        format: FORMAT,
        reason,
    };
    let mut pos = 0usize;
    let line = |pos: &mut usize| -> Option<String> {
        let start = *pos;
        let end = bytes[start..].iter().position(|&b| b == b'\n')? + start;
        *pos = end + 1;
        Some(String::from_utf8_lossy(&bytes[start..end]).into_owned())
    };
    let first = line(&mut pos).ok_or_else(|| err("missing header".into()))?;
    if !first.starts_with("#?") {
        return Err(err("missing #? magic".into()));
    }
    loop {
        let l = line(&mut pos).ok_or_else(|| err("header never ends".into()))?;
        if l.is_empty() {
            break;
        }
        if let Some(fmt) = l.strip_prefix("FORMAT=") {
            if fmt.trim() != "32-bit_rle_rgbe" {
                return Err(err(format!(
                    "pixel format {} is not supported (32-bit_rle_rgbe expected)",
                    fmt.trim()
                )));
            }
        }
    }
    let res = line(&mut pos).ok_or_else(|| err("missing resolution line".into()))?;
    let parts: Vec<&str> = res.split_whitespace().collect();
    let (height, width) = match parts.as_slice() {
        ["-Y", h, "+X", w] => (parse_dim(h), parse_dim(w)),
        _ => {
            return Err(err(format!(
                "resolution line {res:?} is not supported (only \"-Y H +X W\")"
            )))
        }
    };
    let (Some(width), Some(height)) = (width, height) else {
        return Err(err(format!("bad resolution line {res:?}")));
    };
    let mut texels = Vec::with_capacity(width as usize * height as usize);
    let mut scan = vec![[0u8; 4]; width as usize];
    for y in 0..height {
        pos =
            read_scanline(bytes, pos, &mut scan).map_err(|r| err(format!("scanline {y}: {r}")))?;
        texels.extend(scan.iter().map(|&p| rgbe_to_f32(p)));
    }
    Ok(Equirect {
        width,
        height,
        source_channels: 3,
        texels,
    })
}

fn parse_dim(s: &str) -> Option<u32> {
    s.parse::<u32>().ok().filter(|&v| v > 0 && v <= 1 << 16)
}

/// Decodes one RGBE texel with Ward's convention (see the module docs).
#[must_use]
pub fn rgbe_to_f32(p: [u8; 4]) -> [f32; 3] {
    if p[3] == 0 {
        return [0.0; 3];
    }
    let f = f32::from_bits(((i32::from(p[3]) - 136 + 127).clamp(1, 254) as u32) << 23);
    // 2^(e-136) for e in 1..=255 is always a normal f32 except e < 10 (denormal):
    let f = if i32::from(p[3]) - 136 < -126 {
        (f64::from(p[3]) - 136.0).exp2() as f32
    } else {
        f
    };
    [
        f32::from(p[0]) * f,
        f32::from(p[1]) * f,
        f32::from(p[2]) * f,
    ]
}

fn read_scanline(
    bytes: &[u8],
    mut pos: usize,
    scan: &mut [[u8; 4]],
) -> std::result::Result<usize, String> {
    let w = scan.len();
    let get = |p: usize| {
        bytes
            .get(p)
            .copied()
            .ok_or_else(|| "file is truncated".to_string())
    };
    let (b0, b1, b2, b3) = (get(pos)?, get(pos + 1)?, get(pos + 2)?, get(pos + 3)?);
    let new_rle = (8..0x8000).contains(&w) && b0 == 2 && b1 == 2 && b2 & 0x80 == 0;
    if !new_rle {
        // Flat scanline (old-style RLE runs start with 1,1,1 and are not supported).
        for t in scan.iter_mut() {
            let p = [get(pos)?, get(pos + 1)?, get(pos + 2)?, get(pos + 3)?];
            if p[0] == 1 && p[1] == 1 && p[2] == 1 {
                return Err("old-style RLE is not supported".into());
            }
            *t = p;
            pos += 4;
        }
        return Ok(pos);
    }
    let len = (usize::from(b2) << 8) | usize::from(b3);
    if len != w {
        return Err(format!("RLE scanline width {len} != image width {w}"));
    }
    pos += 4;
    for c in 0..4 {
        let mut x = 0;
        while x < w {
            let n = usize::from(get(pos)?);
            pos += 1;
            if n > 128 {
                let run = n - 128;
                let v = get(pos)?;
                pos += 1;
                if x + run > w {
                    return Err("RLE run overflows the scanline".into());
                }
                for t in &mut scan[x..x + run] {
                    t[c] = v;
                }
                x += run;
            } else {
                if n == 0 || x + n > w {
                    return Err("bad RLE literal count".into());
                }
                for t in &mut scan[x..x + n] {
                    t[c] = get(pos)?;
                    pos += 1;
                }
                x += n;
            }
        }
    }
    Ok(pos)
}

/// Reads a Radiance file.
///
/// # Errors
/// As [`decode`], plus [`Error::Io`].
pub fn read(path: &Path) -> Result<Equirect> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(w: u32, h: u32) -> Vec<u8> {
        format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes()
    }

    #[test]
    fn flat_file_decodes_with_ward_convention() {
        let mut b = header(2, 1);
        b.extend_from_slice(&[128, 64, 0, 129, 1, 2, 3, 0]);
        let img = decode(Path::new("t.hdr"), &b).unwrap();
        // 128 * 2^(129-136) = 1.0, 64 * 2^-7 = 0.5; e = 0 is black.
        assert_eq!(img.texels, vec![[1.0, 0.5, 0.0], [0.0, 0.0, 0.0]]);
    }

    #[test]
    fn rle_file_decodes() {
        let w = 10u32;
        let mut b = header(w, 1);
        b.extend_from_slice(&[2, 2, 0, w as u8]);
        for c in 0..4u8 {
            if c == 3 {
                b.extend_from_slice(&[128 + 10, 129]); // a run of 10
            } else {
                b.push(10); // literal of 10
                b.extend((0..10).map(|i| i * 10 + c));
            }
        }
        let img = decode(Path::new("t.hdr"), &b).unwrap();
        assert_eq!(img.texels[3], [30.0 / 128.0, 31.0 / 128.0, 32.0 / 128.0]);
    }

    #[test]
    fn bad_files_are_errors_not_panics() {
        for bad in [
            &b""[..],
            b"P6\n",
            b"#?RADIANCE\n\n-Y 2 +X 2\n\x01",
            b"#?RADIANCE\n\n+X 2 -Y 2\n",
        ] {
            let e = decode(Path::new("bad.hdr"), bad).unwrap_err().to_string();
            assert!(e.contains("bad.hdr"), "{e}");
        }
        let mut b = header(16, 1);
        b.extend_from_slice(&[2, 2, 0, 16, 200, 1]); // run longer than the line
        assert!(decode(Path::new("x.hdr"), &b).is_err());
    }
}

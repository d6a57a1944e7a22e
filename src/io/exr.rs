//! OpenEXR reader (every compression, f16/f32/u32, scanline or tiled, through the `exr`
//! crate; the first layer with R, G and B channels, its largest resolution level) and
//! the LUT writer (f32 R, G channels with the metadata as string attributes).

use super::limits::{self, EXR_REASON_CHARS};
use crate::texture::Equirect;
use crate::Result;
use half::f16;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

const FORMAT: &str = "OpenEXR";

/// Decodes an EXR file already read into memory; `path` names it in errors.
///
/// Before anything is allocated from the header's sizes, the layer to be read (the
/// first with R, G and B channels) must be within [`limits::check_size`], its pixel
/// data must fit the file ([`limits::exr_max_expansion`]) and its blocks
/// [`limits::MAX_EXR_BLOCK_BYTES`]; then every chunk of it is read (compressed, not
/// decoded), so a truncated file fails before any pixel is stored. The pixels are kept
/// in rows allocated as blocks decode.
///
/// # Errors
/// [`Error::Decode`](crate::Error::Decode) naming the file, what broke (the header, the
/// offset table, a chunk by its index, the pixel data) and the `exr` crate's reason.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Equirect> {
    use exr::block::reader::ChunksReader;
    use exr::prelude::*;
    let err = |reason: String| crate::Error::Decode {
        path: path.to_path_buf(),
        format: FORMAT,
        reason,
    };
    let exr_err = |place: &str, e: exr::error::Error| {
        let why = match e {
            // What `exr` makes of an unexpected end of file.
            exr::error::Error::Invalid(ref m) if m == "reference to missing bytes" => {
                format!("file is truncated ({} bytes)", bytes.len())
            }
            e => limits::printable_str(&e.to_string(), EXR_REASON_CHARS),
        };
        err(format!("{place}: {why}"))
    };
    let chunks = exr::block::read(Cursor::new(bytes), false).map_err(|e| exr_err("header", e))?;
    // The layer `first_valid_layer` picks below; without one it reports the error.
    let mut chunk_count = None;
    if let Some(layer) = chunks.headers().iter().position(has_rgb) {
        check_layer(&chunks.headers()[layer], bytes.len() as u64).map_err(err)?;
        let reader = exr::block::read(Cursor::new(bytes), false)
            .map_err(|e| exr_err("header", e))?
            .filter_chunks(false, |_, tile, block| {
                block.layer == layer && tile.is_largest_resolution_level()
            })
            .map_err(|e| exr_err("offset table", e))?;
        let n = reader.expected_chunk_count();
        chunk_count = Some(n);
        // Numbered in file order, as the decode below reads them.
        for (k, chunk) in reader.enumerate() {
            chunk.map_err(|e| exr_err(&format!("chunk {k} of {n}"), e))?;
        }
    }
    // f16 colour is kept as f16 (every f16 is exact in f32 and back); the choice is
    // made once from the layer's header, so each storage has its own per-pixel loop.
    let half = chunks
        .headers()
        .iter()
        .find(|h| has_rgb(h))
        .is_some_and(|h| {
            ["R", "G", "B"].iter().all(|n| {
                h.channels
                    .list
                    .iter()
                    .find(|c| c.name == **n)
                    .is_some_and(|c| c.sample_type == exr::meta::attribute::SampleType::F16)
            })
        });
    let (rows, channels, size) = if half {
        let to_half = |r, g, b| [f16::from_f32(r), f16::from_f32(g), f16::from_f32(b)];
        let (rows, channels, size) = decode_rows(chunks, chunk_count, &exr_err, to_half)?;
        (AnyRows::Half(rows), channels, size)
    } else {
        let (rows, channels, size) =
            decode_rows(chunks, chunk_count, &exr_err, |r, g, b| [r, g, b])?;
        (AnyRows::F32(rows), channels, size)
    };
    let (width, height) = (u32::try_from(size.width()), u32::try_from(size.height()));
    let (Ok(width), Ok(height)) = (width, height) else {
        return Err(err("image too large".into()));
    };
    Ok(match rows {
        AnyRows::Half(rows) => Equirect::from_f16(width, height, channels, rows.finish()),
        AnyRows::F32(rows) => Equirect::from_f32(width, height, channels, rows.finish()),
    })
}

/// Decodes the first layer with R, G and B into rows of `T` (`texel` converts each
/// pixel's f32 values), in file order, so a failure's message names the chunk that
/// broke (`chunk_count` from the pre-read). Returns the rows, the source channel count
/// and the size.
fn decode_rows<T: Copy + Default + Send + Sync + 'static>(
    chunks: exr::block::reader::Reader<Cursor<&[u8]>>,
    chunk_count: Option<usize>,
    exr_err: &dyn Fn(&str, exr::error::Error) -> crate::Error,
    texel: impl Fn(f32, f32, f32) -> T + Copy + Send + Sync + 'static,
) -> Result<(Rows<T>, u8, exr::math::Vec2<usize>)> {
    use exr::prelude::*;
    // Chunks read so far by the decode: the one failing is the last one read.
    // In file order, on this thread: `exr`'s parallel decompressor runs on a pool of its
    // own (one thread per core whatever the caller's budget, and a panic in a codec
    // there aborts the process instead of unwinding to the caller).
    let chunks_read = std::cell::Cell::new(0usize);
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, channels| {
                let has_alpha = channels.3.is_some();
                (
                    Rows::new(size.width(), size.height()),
                    if has_alpha { 4u8 } else { 3u8 },
                )
            },
            move |(rows, _), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                rows.set(pos.x(), pos.y(), texel(r, g, b));
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .on_progress(|_| chunks_read.set(chunks_read.get() + 1))
        .from_chunks(chunks)
        .map_err(|e| match (chunks_read.get(), chunk_count) {
            (0, _) => exr_err("pixel data", e),
            (k, Some(n)) => exr_err(&format!("chunk {} of {n}", k - 1), e),
            (k, None) => exr_err(&format!("chunk {}", k - 1), e),
        })?;
    let size = image.layer_data.size;
    let (rows, channels) = image.layer_data.channel_data.pixels;
    Ok((rows, channels, size))
}

/// Whether `exr`'s `rgba_channels` reader can read this header: flat, with channels
/// named exactly R, G and B.
fn has_rgb(header: &exr::meta::header::Header) -> bool {
    let names = &header.channels.list;
    !header.deep
        && ["R", "G", "B"]
            .iter()
            .all(|n| names.iter().any(|c| c.name == **n))
}

/// The limits (module [`limits`]) for the layer about to be read, from its header alone.
fn check_layer(
    header: &exr::meta::header::Header,
    file_len: u64,
) -> std::result::Result<(), String> {
    use exr::meta::BlockDescription;
    let (w, h) = (
        header.layer_size.width() as u64,
        header.layer_size.height() as u64,
    );
    limits::check_size(w, h).map_err(|r| format!("data window {r}"))?;
    // Within the size limits: no product below overflows u64.
    let channels = &header.channels.list;
    let bytes_per_texel: u64 = channels
        .iter()
        .map(|c| c.sample_type.bytes_per_sample() as u64)
        .sum();
    // Full resolution only (the level read), subsampled channels at their own size.
    let raw: u64 = channels
        .iter()
        .map(|c| {
            let (sx, sy) = (c.sampling.x().max(1) as u64, c.sampling.y().max(1) as u64);
            (w / sx) * (h / sy) * c.sample_type.bytes_per_sample() as u64
        })
        .sum();
    let expansion = limits::exr_max_expansion(header.compression);
    let holds = file_len.saturating_mul(expansion);
    if raw > holds {
        return Err(format!(
            "data window declares {w} x {h} texels ({raw} bytes); {file_len} bytes of {} \
             hold at most {holds} ({expansion}:1)",
            header
                .compression
                .to_string()
                .trim_end_matches(" compression")
        ));
    }
    let (bw, bh) = match header.blocks {
        BlockDescription::ScanLines => (w, header.compression.scan_lines_per_block() as u64),
        BlockDescription::Tiles(t) => (t.tile_size.width() as u64, t.tile_size.height() as u64),
    };
    let block = bw.min(w) * bh.min(h) * bytes_per_texel;
    if block > limits::MAX_EXR_BLOCK_BYTES {
        return Err(format!(
            "blocks of {} x {} texels ({block} bytes) exceed the limit of {} bytes",
            bw.min(w),
            bh.min(h),
            limits::MAX_EXR_BLOCK_BYTES
        ));
    }
    Ok(())
}

/// The decoded texels in the precision of the file's R, G and B channels: f16 when all
/// three are f16, else f32.
enum AnyRows {
    Half(Rows<[f16; 3]>),
    F32(Rows<[f32; 3]>),
}

/// Decoded texels, allocated a row at a time as blocks arrive: rows 0..n contiguous in
/// `dense` (already the output's layout) and rows that arrive ahead of them (decreasing
/// or random line order) apart until the rows before them are in. So memory follows
/// the pixel data present, not the header's size, and an in-order file is never copied.
struct Rows<T> {
    width: usize,
    height: usize,
    /// Rows `0..done`, row-major.
    dense: Vec<T>,
    done: usize,
    ahead: BTreeMap<usize, Vec<T>>,
}

impl<T: Copy + Default> Rows<T> {
    fn new(width: usize, height: usize) -> Self {
        Rows {
            width,
            height,
            dense: Vec::new(),
            done: 0,
            ahead: BTreeMap::new(),
        }
    }

    fn set(&mut self, x: usize, y: usize, v: T) {
        if y >= self.done {
            if y == self.done {
                self.push_row(None);
            } else {
                let w = self.width;
                self.ahead.entry(y).or_insert_with(|| vec![T::default(); w])[x] = v;
                return;
            }
        }
        self.dense[y * self.width + x] = v;
    }

    /// Appends row `done` (`row`, or zeros) and every row after it already decoded.
    fn push_row(&mut self, row: Option<Vec<T>>) {
        let (w, total) = (self.width, self.width * self.height);
        let mut row = row;
        loop {
            let len = self.dense.len();
            if self.dense.capacity() < len + w {
                // Doubling, but never past the image's size: the final vector is exact.
                self.dense.reserve_exact(len.max(w).min(total - len));
            }
            match row.take() {
                Some(r) => self.dense.extend_from_slice(&r),
                None => self.dense.resize(len + w, T::default()),
            }
            self.done += 1;
            match self.ahead.remove(&self.done) {
                Some(r) => row = Some(r),
                None => break,
            }
        }
    }

    /// The texels, row 0 first; rows no block covered are zero.
    fn finish(mut self) -> Vec<T> {
        while self.done < self.height {
            let row = self.ahead.remove(&self.done);
            self.push_row(row);
        }
        self.dense
    }
}

/// Encodes a two-channel f32 image (row 0 first) as EXR with string attributes.
///
/// # Errors
/// [`Error::Encode`] if the exr crate fails.
pub fn encode_rg(
    width: u32,
    height: u32,
    texels: &[[f32; 2]],
    attributes: &[(String, String)],
) -> Result<Vec<u8>> {
    use exr::prelude::*;
    let (w, h) = (width as usize, height as usize);
    let r: Vec<f32> = texels.iter().map(|t| t[0]).collect();
    let g: Vec<f32> = texels.iter().map(|t| t[1]).collect();
    let channels = AnyChannels::sort(smallvec::smallvec![
        AnyChannel::new("R", FlatSamples::F32(r)),
        AnyChannel::new("G", FlatSamples::F32(g)),
    ]);
    let mut attrs = LayerAttributes::default();
    for (k, v) in attributes {
        attrs.other.insert(
            Text::from(k.as_str()),
            AttributeValue::Text(Text::from(v.as_str())),
        );
    }
    let layer = Layer::new((w, h), attrs, Encoding::SMALL_LOSSLESS, channels);
    let image = Image::from_layer(layer);
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut out)
        .map_err(|e| crate::Error::encode(FORMAT, e.to_string()))?;
    sorted_header(out.into_inner())
}

/// Puts a single-part file's header attributes in name order. The `exr` crate writes
/// custom attributes in `HashMap` order, which changes from run to run; the header's
/// length does not change with the order, so the offset table after it stays valid and
/// the same image and attributes give the same bytes every time.
///
/// # Errors
/// [`Error::Encode`] if the header is not a well-formed single-part header.
fn sorted_header(mut bytes: Vec<u8>) -> Result<Vec<u8>> {
    let bad = || crate::Error::encode(FORMAT, "cannot canonicalise the header");
    // magic (4) + version (4), then attributes: name\0 type\0 size(u32 le) value, ending
    // with a lone \0.
    let mut pos = 8usize;
    let mut attrs: Vec<(usize, usize)> = Vec::new();
    let cstr_end = |from: usize| bytes[from..].iter().position(|&b| b == 0).map(|n| from + n);
    loop {
        let name_end = cstr_end(pos).ok_or_else(bad)?;
        if name_end == pos {
            break;
        }
        let type_end = cstr_end(name_end + 1).ok_or_else(bad)?;
        let size_at = type_end + 1;
        let size = bytes
            .get(size_at..size_at + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
            .ok_or_else(bad)? as usize;
        let end = size_at + 4 + size;
        if end > bytes.len() {
            return Err(bad());
        }
        attrs.push((pos, end));
        pos = end;
    }
    let (start, header_end) = (8, pos);
    let mut sorted: Vec<&[u8]> = attrs.iter().map(|&(a, b)| &bytes[a..b]).collect();
    // Names are unique and NUL-terminated, so ordering by the whole record orders by name.
    sorted.sort_unstable();
    let header: Vec<u8> = sorted.concat();
    bytes[start..header_end].copy_from_slice(&header);
    Ok(bytes)
}

/// Encodes a probe as an f32 RGB EXR (ZIP-compressed, lossless).
///
/// # Errors
/// [`Error::Encode`] if the exr crate fails.
pub fn encode_rgb(probe: &Equirect) -> Result<Vec<u8>> {
    use exr::prelude::*;
    let (w, h) = (probe.width as usize, probe.height as usize);
    let plane = |c: usize| -> Vec<f32> { probe.iter().map(|t| t[c]).collect() };
    let channels = AnyChannels::sort(smallvec::smallvec![
        AnyChannel::new("R", FlatSamples::F32(plane(0))),
        AnyChannel::new("G", FlatSamples::F32(plane(1))),
        AnyChannel::new("B", FlatSamples::F32(plane(2))),
    ]);
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    let mut out = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut out)
        .map_err(|e| crate::Error::encode(FORMAT, e.to_string()))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::equirect::ProbeTexels;
    use exr::prelude::*;

    /// An uncompressed RGB EXR of `w` x `h` with the given channel planes.
    fn write(w: usize, h: usize, channels: [FlatSamples; 3]) -> Vec<u8> {
        let [r, g, b] = channels;
        let channels = AnyChannels::sort(smallvec::smallvec![
            AnyChannel::new("R", r),
            AnyChannel::new("G", g),
            AnyChannel::new("B", b),
        ]);
        let layer = Layer::new(
            (w, h),
            LayerAttributes::default(),
            Encoding::UNCOMPRESSED,
            channels,
        );
        let mut out = Cursor::new(Vec::new());
        Image::from_layer(layer)
            .write()
            .to_buffered(&mut out)
            .unwrap();
        out.into_inner()
    }

    #[test]
    fn f16_colour_is_kept_as_f16_bit_for_bit() {
        // Every f16 bit pattern but NaNs, one per texel, in each channel (shifted).
        let halves: Vec<f16> = (0..=u16::MAX)
            .map(f16::from_bits)
            .filter(|h| !h.is_nan())
            .collect();
        let n = halves.len();
        let (w, h) = (n / 4, 4);
        let plane =
            |shift: usize| -> Vec<f16> { (0..w * h).map(|k| halves[(k + shift) % n]).collect() };
        let planes = [plane(0), plane(1), plane(2)];
        let bytes = write(w, h, planes.clone().map(FlatSamples::F16));
        let probe = decode(Path::new("t.exr"), &bytes).unwrap();
        let ProbeTexels::Half(stored) = probe.storage() else {
            panic!(
                "f16 channels kept as {:?}",
                probe.storage().bytes_per_texel()
            );
        };
        assert_eq!(probe.storage_bytes(), 6 * (w * h) as u64);
        for (k, t) in stored.iter().enumerate() {
            for c in 0..3 {
                assert_eq!(
                    t[c].to_bits(),
                    planes[c][k].to_bits(),
                    "texel {k} channel {c}"
                );
                assert_eq!(probe.texel(k)[c].to_bits(), planes[c][k].to_f32().to_bits());
            }
        }
    }

    #[test]
    fn mixed_precision_colour_is_kept_as_f32() {
        let (w, h) = (8, 4);
        let big = 1.0e6f32; // beyond f16
        let bytes = write(
            w,
            h,
            [
                FlatSamples::F16(vec![f16::from_f32(0.5); w * h]),
                FlatSamples::F16(vec![f16::ONE; w * h]),
                FlatSamples::F32(vec![big; w * h]),
            ],
        );
        let probe = decode(Path::new("t.exr"), &bytes).unwrap();
        assert!(matches!(probe.storage(), ProbeTexels::F32(_)));
        assert_eq!(probe.texel(5), [0.5, 1.0, big]);
    }
}

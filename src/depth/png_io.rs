//! 16-bit and 8-bit greyscale PNG encode/decode into reusable buffers.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

use super::SeqError;

fn png_err(path: &Path, e: impl std::fmt::Display) -> SeqError {
    SeqError::Png { path: path.to_path_buf(), msg: e.to_string() }
}

/// What a decoded PNG held.
pub struct Decoded {
    pub width: u32,
    pub height: u32,
}

/// Decode a 16-bit greyscale PNG into `out`. Any other kind is refused: an 8-bit image is
/// no depth (its 255 levels would read as millimetres), whatever its size.
pub fn read_gray16(path: &Path, out: &mut Vec<u16>, scratch: &mut Vec<u8>) -> Result<Decoded, SeqError> {
    let file = File::open(path).map_err(|e| SeqError::io(path, e))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info().map_err(|e| png_err(path, e))?;
    let size = reader.output_buffer_size().ok_or_else(|| png_err(path, "image too large"))?;
    scratch.clear();
    scratch.resize(size, 0);
    let info = reader.next_frame(scratch).map_err(|e| png_err(path, e))?;
    let (w, h) = (info.width, info.height);
    let n = w as usize * h as usize;
    out.clear();
    match (info.color_type, info.bit_depth) {
        (png::ColorType::Grayscale, png::BitDepth::Sixteen) => {
            out.extend(scratch[..n * 2].chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])));
        }
        (ct, bd) => return Err(png_err(path, format!("expected 16-bit greyscale depth, found {ct:?} at {bd:?} bits"))),
    }
    Ok(Decoded { width: w, height: h })
}

/// Decode an 8-bit greyscale PNG (part labels) into `out`.
pub fn read_gray8(path: &Path, out: &mut Vec<u8>) -> Result<Decoded, SeqError> {
    let file = File::open(path).map_err(|e| SeqError::io(path, e))?;
    let decoder = png::Decoder::new(BufReader::new(file));
    let mut reader = decoder.read_info().map_err(|e| png_err(path, e))?;
    let size = reader.output_buffer_size().ok_or_else(|| png_err(path, "image too large"))?;
    out.clear();
    out.resize(size, 0);
    let info = reader.next_frame(out).map_err(|e| png_err(path, e))?;
    if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Eight {
        return Err(png_err(path, format!("expected 8-bit greyscale labels, found {:?} at {:?} bits", info.color_type, info.bit_depth)));
    }
    out.truncate(info.width as usize * info.height as usize);
    Ok(Decoded { width: info.width, height: info.height })
}

/// Decode an RGB(A) 8-bit PNG into `out` as interleaved bytes; returns the channel count.
pub fn read_rgb8(path: &Path, out: &mut Vec<u8>) -> Result<(Decoded, usize), SeqError> {
    let file = File::open(path).map_err(|e| SeqError::io(path, e))?;
    let decoder = png::Decoder::new(BufReader::new(file));
    let mut reader = decoder.read_info().map_err(|e| png_err(path, e))?;
    let size = reader.output_buffer_size().ok_or_else(|| png_err(path, "image too large"))?;
    out.clear();
    out.resize(size, 0);
    let info = reader.next_frame(out).map_err(|e| png_err(path, e))?;
    let ch = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
        (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
        (ct, bd) => return Err(png_err(path, format!("expected 8-bit RGB, found {ct:?} at {bd:?} bits"))),
    };
    out.truncate(info.width as usize * info.height as usize * ch);
    Ok((Decoded { width: info.width, height: info.height }, ch))
}

fn encode(path: &Path, w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, bytes: &[u8]) -> Result<(), SeqError> {
    let file = File::create(path).map_err(|e| SeqError::io(path, e))?;
    let mut bw = BufWriter::new(file);
    {
        let mut enc = png::Encoder::new(&mut bw, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(|e| png_err(path, e))?;
        writer.write_image_data(bytes).map_err(|e| png_err(path, e))?;
        writer.finish().map_err(|e| png_err(path, e))?;
    }
    bw.flush().map_err(|e| SeqError::io(path, e))
}

/// Encode 16-bit greyscale. `scratch` holds the big-endian bytes between calls.
pub fn write_gray16(path: &Path, w: u32, h: u32, data: &[u16], scratch: &mut Vec<u8>) -> Result<(), SeqError> {
    scratch.clear();
    scratch.extend(data.iter().flat_map(|v| v.to_be_bytes()));
    encode(path, w, h, png::ColorType::Grayscale, png::BitDepth::Sixteen, scratch)
}

/// Encode 8-bit greyscale.
pub fn write_gray8(path: &Path, w: u32, h: u32, data: &[u8]) -> Result<(), SeqError> {
    encode(path, w, h, png::ColorType::Grayscale, png::BitDepth::Eight, data)
}

/// Encode 8-bit RGB (used by dataset fixtures and previews).
pub fn write_rgb8(path: &Path, w: u32, h: u32, data: &[u8]) -> Result<(), SeqError> {
    encode(path, w, h, png::ColorType::Rgb, png::BitDepth::Eight, data)
}

//! Intel RealSense recordings: ROS bag v1 files as librealsense's recorder writes them
//! (`rs.recorder`, the RealSense Viewer). Read natively, only the parts needed:
//!
//! - the file: `#ROSBAG V2.0\n`, then records of `header_len`, header fields `name=value`,
//!   `data_len`, data; op 0x03 bag header, 0x05 chunk (compression `none` or `lz4`, an LZ4
//!   frame), inside chunks op 0x07 connection (topic, type) and op 0x02 message (conn, time);
//! - topics: `/device_0/sensor_N/Depth_0/image/data` (`sensor_msgs/Image`, `mono16`/`16UC1`,
//!   one frame each), `.../Depth_0/info/camera_info` (`sensor_msgs/CameraInfo`: size and `K`,
//!   the intrinsics) and `.../option/Depth_Units/value` (`std_msgs/Float32`, metres per unit:
//!   0.001 for 1 mm, 0.0001 for 0.1 mm), which becomes `depth_scale_mm`.
//!
//! Frames are located at open; each read decompresses its chunk (the last chunk is cached).

use std::path::{Path, PathBuf};

use super::super::seq::SequenceMeta;
use super::super::{DepthFrame, FrameTruth, Intrinsics, SeqError, SequenceReader};

const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

struct FrameRef {
    chunk: usize,
    offset: usize,
    len: usize,
    t_ms: f64,
}

pub struct BagReader {
    path: PathBuf,
    meta: SequenceMeta,
    /// Compressed chunk bodies: (compression, data, uncompressed size).
    chunks: Vec<(String, std::ops::Range<usize>, usize)>,
    file: Vec<u8>,
    frames: Vec<FrameRef>,
    cache: Option<(usize, Vec<u8>)>,
}

fn bad(path: &Path, msg: impl Into<String>) -> SeqError {
    SeqError::invalid(path, msg.into())
}

/// Header fields of one record.
fn fields(h: &[u8]) -> Vec<(&[u8], &[u8])> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 4 <= h.len() {
        let l = u32::from_le_bytes([h[i], h[i + 1], h[i + 2], h[i + 3]]) as usize;
        i += 4;
        let Some(f) = h.get(i..i + l) else { break };
        i += l;
        if let Some(eq) = f.iter().position(|&c| c == b'=') {
            out.push((&f[..eq], &f[eq + 1..]));
        }
    }
    out
}

fn field<'a>(f: &[(&'a [u8], &'a [u8])], name: &str) -> Option<&'a [u8]> {
    f.iter().find(|(k, _)| *k == name.as_bytes()).map(|(_, v)| *v)
}

fn u32_of(v: Option<&[u8]>) -> Option<u32> {
    v.and_then(|v| v.get(..4)).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Walk the records in `d[start..end]`, calling `f(header fields, data range)`.
fn records(
    d: &[u8],
    mut pos: usize,
    end: usize,
    path: &Path,
    mut f: impl FnMut(&[(&[u8], &[u8])], std::ops::Range<usize>) -> Result<(), SeqError>,
) -> Result<(), SeqError> {
    while pos < end {
        let rd = |p: usize| d.get(p..p + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        let hl = rd(pos).ok_or_else(|| bad(path, format!("truncated record header at byte {pos}")))?;
        let h = d.get(pos + 4..pos + 4 + hl).ok_or_else(|| bad(path, format!("truncated record header at byte {pos}")))?;
        let dpos = pos + 4 + hl;
        let dl = rd(dpos).ok_or_else(|| bad(path, format!("truncated record data at byte {dpos}")))?;
        if dpos + 4 + dl > end {
            return Err(bad(path, format!("a record at byte {pos} runs past the end ({} bytes)", dpos + 4 + dl - end)));
        }
        f(&fields(h), dpos + 4..dpos + 4 + dl)?;
        pos = dpos + 4 + dl;
    }
    Ok(())
}

/// A little-endian cursor over a ROS message.
struct Msg<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Msg<'a> {
    fn u32(&mut self) -> Option<u32> {
        let v = self.b.get(self.i..self.i + 4)?;
        self.i += 4;
        Some(u32::from_le_bytes([v[0], v[1], v[2], v[3]]))
    }
    fn f64(&mut self) -> Option<f64> {
        let v = self.b.get(self.i..self.i + 8)?;
        self.i += 8;
        Some(f64::from_le_bytes(v.try_into().ok()?))
    }
    fn bytes(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()? as usize;
        let v = self.b.get(self.i..self.i + n)?;
        self.i += n;
        Some(v)
    }
    fn u8(&mut self) -> Option<u8> {
        let v = *self.b.get(self.i)?;
        self.i += 1;
        Some(v)
    }
    /// std_msgs/Header: seq, stamp, frame_id.
    fn header(&mut self) -> Option<f64> {
        self.u32()?;
        let (s, ns) = (self.u32()?, self.u32()?);
        self.bytes()?;
        Some(s as f64 * 1000.0 + ns as f64 / 1e6)
    }
}

fn decompress(kind: &str, data: &[u8], size: usize, path: &Path) -> Result<Vec<u8>, SeqError> {
    match kind {
        "none" => Ok(data.to_vec()),
        "lz4" => {
            use std::io::Read;
            let mut out = Vec::with_capacity(size);
            lz4_flex::frame::FrameDecoder::new(data).read_to_end(&mut out).map_err(|e| bad(path, format!("bad LZ4 chunk: {e}")))?;
            Ok(out)
        }
        other => Err(bad(path, format!("chunk compression {other:?} is not supported (none and lz4 are)"))),
    }
}

impl BagReader {
    pub fn open(path: &Path) -> Result<Self, SeqError> {
        let file = std::fs::read(path).map_err(|e| SeqError::io(path, e))?;
        if !file.starts_with(MAGIC) {
            return Err(bad(path, "not a ROS bag v2.0 file (RealSense .bag)"));
        }
        let mut chunks = Vec::new();
        records(&file, MAGIC.len(), file.len(), path, |h, r| {
            if field(h, "op") == Some(&[0x05]) {
                let comp = String::from_utf8_lossy(field(h, "compression").unwrap_or(b"none")).into_owned();
                let size = u32_of(field(h, "size")).unwrap_or(0) as usize;
                chunks.push((comp, r, size));
            }
            Ok(())
        })?;
        // Connections and messages, chunk by chunk.
        let mut topics: Vec<(u32, String)> = Vec::new();
        let mut frames = Vec::new();
        let (mut width, mut height, mut k, mut units) = (0u32, 0u32, None, None::<f32>);
        for (ci, (comp, r, size)) in chunks.iter().enumerate() {
            let body = decompress(comp, &file[r.clone()], *size, path)?;
            records(&body, 0, body.len(), path, |h, dr| {
                match field(h, "op") {
                    Some([0x07]) => {
                        if let (Some(c), Some(t)) = (u32_of(field(h, "conn")), field(h, "topic")) {
                            topics.push((c, String::from_utf8_lossy(t).into_owned()));
                        }
                    }
                    Some([0x02]) => {
                        let conn = u32_of(field(h, "conn")).unwrap_or(u32::MAX);
                        let Some((_, topic)) = topics.iter().find(|(c, _)| *c == conn) else { return Ok(()) };
                        let data = &body[dr.clone()];
                        if topic.contains("/Depth_0/image/data") {
                            let mut m = Msg { b: data, i: 0 };
                            let t = m.header().unwrap_or(0.0);
                            frames.push(FrameRef { chunk: ci, offset: dr.start, len: dr.len(), t_ms: t });
                        } else if topic.contains("/Depth_0/info/camera_info") {
                            let mut m = Msg { b: data, i: 0 };
                            let parsed = (|| {
                                m.header()?;
                                let (h, w) = (m.u32()?, m.u32()?);
                                m.bytes()?; // distortion model
                                let nd = m.u32()? as usize;
                                for _ in 0..nd {
                                    m.f64()?;
                                }
                                let mut kk = [0.0; 9];
                                for v in &mut kk {
                                    *v = m.f64()?;
                                }
                                Some((w, h, kk))
                            })();
                            if let Some((w, h, kk)) = parsed {
                                width = w;
                                height = h;
                                k = Some(Intrinsics { fx: kk[0], fy: kk[4], cx: kk[2], cy: kk[5] });
                            }
                        } else if topic.ends_with("/option/Depth_Units/value") {
                            units = data.get(..4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                        }
                    }
                    _ => {}
                }
                Ok(())
            })?;
        }
        if frames.is_empty() {
            return Err(bad(path, "no depth stream (/device_0/sensor_*/Depth_0/image/data) in this bag"));
        }
        frames.sort_by(|a, b| a.t_ms.total_cmp(&b.t_ms));
        let intrinsics = k.ok_or_else(|| bad(path, "no camera_info for the depth stream: the intrinsics are unknown"))?;
        let scale_mm = units.map_or(1.0, |u| u as f64 * 1000.0);
        let span = frames.last().map_or(0.0, |f| f.t_ms) - frames[0].t_ms;
        let fps = if frames.len() > 1 && span > 0.0 { (frames.len() - 1) as f64 * 1000.0 / span } else { 30.0 };
        let mut meta = SequenceMeta::new(width, height, intrinsics, scale_mm, fps, "realsense-bag");
        meta.frames = frames.len() as u64;
        meta.validate(path)?;
        Ok(BagReader { path: path.to_path_buf(), meta, chunks, file, frames, cache: None })
    }
}

impl SequenceReader for BagReader {
    fn meta(&self) -> &SequenceMeta {
        &self.meta
    }

    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError> {
        let f = self.frames.get(i).ok_or_else(|| bad(&self.path, format!("no frame {i} (the bag has {})", self.frames.len())))?;
        if self.cache.as_ref().is_none_or(|(c, _)| *c != f.chunk) {
            let (comp, r, size) = &self.chunks[f.chunk];
            self.cache = Some((f.chunk, decompress(comp, &self.file[r.clone()], *size, &self.path)?));
        }
        let body = self.cache.as_ref().map(|(_, b)| b.as_slice()).unwrap_or(&[]);
        let data = body.get(f.offset..f.offset + f.len).ok_or_else(|| bad(&self.path, format!("frame {i}: message out of its chunk")))?;
        let mut m = Msg { b: data, i: 0 };
        let parsed = (|| {
            m.header()?;
            let (h, w) = (m.u32()?, m.u32()?);
            let enc = m.bytes()?;
            let big = m.u8()?;
            let step = m.u32()? as usize;
            let px = m.bytes()?;
            Some((w, h, enc, big, step, px))
        })();
        let (w, h, enc, big, step, px) = parsed.ok_or_else(|| bad(&self.path, format!("frame {i}: truncated sensor_msgs/Image")))?;
        if enc != b"mono16" && enc != b"16UC1" && enc != b"z16" {
            return Err(bad(&self.path, format!("frame {i}: depth encoding {:?} is not 16-bit", String::from_utf8_lossy(enc))));
        }
        if w != self.meta.width || h != self.meta.height || step < 2 * w as usize || px.len() < step * h as usize {
            return Err(bad(
                &self.path,
                format!("frame {i}: {w}x{h} step {step} with {} bytes does not fit {}x{}", px.len(), self.meta.width, self.meta.height),
            ));
        }
        out.reset(w, h, self.meta.depth_scale_mm as f32);
        for y in 0..h as usize {
            for x in 0..w as usize {
                let b = [px[y * step + 2 * x], px[y * step + 2 * x + 1]];
                out.raw[y * w as usize + x] = if big != 0 { u16::from_be_bytes(b) } else { u16::from_le_bytes(b) };
            }
        }
        Ok(())
    }

    fn truth(&self, _i: usize) -> Option<&FrameTruth> {
        None
    }

    fn has_truth(&self) -> bool {
        false
    }

    fn time_ms(&self, i: usize) -> f64 {
        self.frames.get(i).map_or(0.0, |f| f.t_ms - self.frames[0].t_ms)
    }

    fn format_name(&self) -> &'static str {
        "realsense-bag"
    }
}

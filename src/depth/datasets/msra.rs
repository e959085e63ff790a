//! MSRA 2015 (Sun et al. 2015): per gesture folder `NNNNNN_depth.bin` files and `joint.txt`.
//! A `.bin` holds six little-endian u32 (image width, height, and the bounding box left,
//! top, right, bottom), then `(right-left)·(bottom-top)` f32 depths in mm, row-major inside
//! the box. `joint.txt` holds the frame count, then one line of 21 × (x, y, z) per frame in
//! MSRA's convention (y up, z negative), in the order wrist, index MCP-PIP-DIP-tip, middle,
//! ring, little, thumb; converted here to the camera frame (y down, z forward) and the
//! spec's order. Camera: 320x240, f = 241.42.

use std::fs;
use std::path::{Path, PathBuf};

use super::{dataset_truth, list_dir, parse_floats};
use crate::depth::{DepthFrame, FrameTruth, Intrinsics, SeqError, SequenceMeta, SequenceReader};

pub struct MsraReader {
    meta: SequenceMeta,
    frames: Vec<PathBuf>,
    truth: Vec<FrameTruth>,
    bytes: Vec<u8>,
}

/// MSRA joint index → spec joint index.
fn map_joint(m: usize) -> usize {
    match m {
        0 => 0,
        1..=16 => m + 4, // index, middle, ring, little: MSRA 1..16 → spec 5..20
        _ => m - 16,     // thumb: MSRA 17..20 → spec 1..4
    }
}

impl MsraReader {
    pub fn open(dir: &Path) -> Result<Self, SeqError> {
        let frames: Vec<PathBuf> = list_dir(dir)?.into_iter().filter(|n| n.ends_with("_depth.bin")).map(|n| dir.join(n)).collect();
        if frames.is_empty() {
            return Err(SeqError::invalid(dir, "no NNNNNN_depth.bin files"));
        }
        let jpath = dir.join("joint.txt");
        let mut truth = Vec::new();
        if jpath.exists() {
            let text = fs::read_to_string(&jpath).map_err(|e| SeqError::io(&jpath, e))?;
            let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
            let count: usize = lines
                .next()
                .and_then(|(_, l)| l.trim().parse().ok())
                .ok_or_else(|| SeqError::invalid(&jpath, "line 1: expected the frame count"))?;
            for (n, line) in lines {
                let v = parse_floats(&jpath, n + 1, line)?;
                if v.len() != 63 {
                    return Err(SeqError::invalid(&jpath, format!("line {}: {} numbers, expected 63 (21 joints × x y z)", n + 1, v.len())));
                }
                let mut joints = vec![None; 21];
                for m in 0..21 {
                    joints[map_joint(m)] = Some([v[3 * m], -v[3 * m + 1], -v[3 * m + 2]]);
                }
                let i = truth.len();
                truth.push(dataset_truth(i, i as f64 * 1000.0 / 30.0, joints));
            }
            if truth.len() != count || count != frames.len() {
                return Err(SeqError::invalid(
                    &jpath,
                    format!("says {count} frames, has {} joint lines, and the folder has {} .bin files", truth.len(), frames.len()),
                ));
            }
        }
        let mut meta = SequenceMeta::new(320, 240, Intrinsics::TOF_320X240, 1.0, 30.0, "MSRA 2015 (Intel Creative time-of-flight)");
        meta.frames = frames.len() as u64;
        Ok(MsraReader { meta, frames, truth, bytes: Vec::new() })
    }
}

/// Decode one MSRA `.bin` from `bytes` into `out` (depth rounded to whole mm).
pub fn decode_bin(path: &Path, bytes: &[u8], out: &mut DepthFrame) -> Result<(), SeqError> {
    let word = |i: usize| bytes.get(4 * i..4 * i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let hdr: Option<Vec<u32>> = (0..6).map(word).collect();
    let hdr = hdr.ok_or_else(|| SeqError::invalid(path, "shorter than its 24-byte header"))?;
    let (w, h, l, t, r, b) = (hdr[0], hdr[1], hdr[2], hdr[3], hdr[4], hdr[5]);
    if w == 0 || h == 0 || w > 4096 || h > 4096 || l > r || t > b || r > w || b > h {
        return Err(SeqError::invalid(path, format!("bad header: image {w}x{h}, box [{l},{t})-[{r},{b})")));
    }
    let (bw, bh) = ((r - l) as usize, (b - t) as usize);
    let need = 24 + 4 * bw * bh;
    if bytes.len() < need {
        return Err(SeqError::invalid(path, format!("truncated: {} bytes, the header needs {need}", bytes.len())));
    }
    out.reset(w, h, 1.0);
    for y in 0..bh {
        for x in 0..bw {
            let o = 24 + 4 * (y * bw + x);
            let d = f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            let d = if d.is_finite() && d > 0.0 { d.round().min(65535.0) as u16 } else { 0 };
            out.raw[(t as usize + y) * w as usize + l as usize + x] = d;
        }
    }
    Ok(())
}

impl SequenceReader for MsraReader {
    fn meta(&self) -> &SequenceMeta {
        &self.meta
    }
    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError> {
        let path = self.frames.get(i).ok_or(SeqError::OutOfRange { frame: i, frames: self.frames.len() })?;
        self.bytes = fs::read(path).map_err(|e| SeqError::io(path, e))?;
        decode_bin(path, &self.bytes, out)?;
        if (out.width, out.height) != (self.meta.width, self.meta.height) {
            return Err(SeqError::WrongSize {
                path: path.clone(),
                want_w: self.meta.width,
                want_h: self.meta.height,
                got_w: out.width,
                got_h: out.height,
            });
        }
        Ok(())
    }
    fn truth(&self, i: usize) -> Option<&FrameTruth> {
        self.truth.get(i)
    }
    fn has_truth(&self) -> bool {
        !self.truth.is_empty()
    }
    fn format_name(&self) -> &'static str {
        "MSRA 2015"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bin(w: u32, h: u32, bx: [u32; 4], depth: f32) -> Vec<u8> {
        let mut b: Vec<u8> = [w, h, bx[0], bx[1], bx[2], bx[3]].iter().flat_map(|v| v.to_le_bytes()).collect();
        for _ in 0..(bx[2] - bx[0]) * (bx[3] - bx[1]) {
            b.extend(depth.to_le_bytes());
        }
        b
    }

    #[test]
    fn reads_a_fixture_written_in_msra_layout() {
        let dir = tempfile::tempdir().expect("tmp");
        fs::write(dir.path().join("000000_depth.bin"), bin(320, 240, [100, 50, 110, 60], 412.6)).expect("bin");
        let mut line = String::new();
        for m in 0..21 {
            line.push_str(&format!("{} {} {} ", m as f32, 10.0, -400.0));
        }
        fs::write(dir.path().join("joint.txt"), format!("1\n{line}\n")).expect("joints");
        assert_eq!(super::super::detect(dir.path()).expect("detect"), "msra");
        let mut r = MsraReader::open(dir.path()).expect("open");
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(0, &mut f).expect("frame");
        assert_eq!((f.mm(105, 55), f.mm(99, 55), f.mm(110, 55)), (413.0, 0.0, 0.0));
        let j = r.truth(0).and_then(|t| t.hands[0].joints.clone()).expect("joints");
        assert_eq!(j[4], Some([20.0, -10.0, 400.0]), "MSRA thumb tip (20) → spec 4, y and z flipped");
        assert_eq!(j[8], Some([4.0, -10.0, 400.0]), "MSRA index tip (4) → spec 8");
    }

    #[test]
    fn truncated_bin_is_a_named_error() {
        let mut b = bin(320, 240, [0, 0, 10, 10], 1.0);
        b.truncate(100);
        let mut f = DepthFrame::new(1, 1, 1.0);
        let e = decode_bin(Path::new("x_depth.bin"), &b, &mut f).expect_err("short").to_string();
        assert!(e.contains("x_depth.bin") && e.contains("truncated"), "{e}");
        let e = decode_bin(Path::new("y.bin"), &b[..10], &mut f).expect_err("header").to_string();
        assert!(e.contains("header"), "{e}");
    }
}

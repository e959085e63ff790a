//! ICVL (Tang et al. 2014): 320x240 16-bit PNG depth in mm from a Senz3D time-of-flight
//! camera, and a labels file whose lines are `IMAGE_PATH u v d` × 16 joints: palm, then
//! thumb, index, middle, ring, little as root, mid, tip. Roots map to the MCP joints
//! (thumb: MCP), mids to PIP (thumb: IP), tips to tips; the palm and the wrist stay `null`.
//! ICVL's joints sit inside the surface, a few mm from the skin.

use std::fs;
use std::path::{Path, PathBuf};

use super::{dataset_truth, list_dir, parse_floats};
use crate::depth::{png_io, DepthFrame, FrameTruth, Intrinsics, SeqError, SequenceMeta, SequenceReader};

/// ICVL joint k (0..16) → spec joint, or `None` for the palm.
const MAP: [Option<usize>; 16] = [
    None,
    Some(2),
    Some(3),
    Some(4),
    Some(5),
    Some(6),
    Some(8),
    Some(9),
    Some(10),
    Some(12),
    Some(13),
    Some(14),
    Some(16),
    Some(17),
    Some(18),
    Some(20),
];

pub struct IcvlReader {
    meta: SequenceMeta,
    frames: Vec<PathBuf>,
    truth: Vec<FrameTruth>,
    scratch: Vec<u8>,
}

impl IcvlReader {
    /// `path` is the labels file, or a folder holding exactly one labels `.txt`.
    pub fn open(path: &Path) -> Result<Self, SeqError> {
        let labels = if path.is_dir() {
            let txt: Vec<String> = list_dir(path)?.into_iter().filter(|n| n.ends_with(".txt")).collect();
            match txt.as_slice() {
                [one] => path.join(one),
                [] => return Err(SeqError::invalid(path, "no ICVL labels .txt file here")),
                _ => return Err(SeqError::invalid(path, format!("several .txt files ({}); name the labels file", txt.join(", ")))),
            }
        } else {
            path.to_path_buf()
        };
        let base = labels.parent().unwrap_or(Path::new(".")).to_path_buf();
        let text = fs::read_to_string(&labels).map_err(|e| SeqError::io(&labels, e))?;
        let k = Intrinsics::TOF_320X240;
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let (img, rest) = line
                .split_once(char::is_whitespace)
                .ok_or_else(|| SeqError::invalid(&labels, format!("line {}: no joints after the image name", n + 1)))?;
            let vals = parse_floats(&labels, n + 1, rest)?;
            if vals.len() != 48 {
                return Err(SeqError::invalid(
                    &labels,
                    format!("line {}: {} numbers, ICVL lines have 48 (16 joints × u v d)", n + 1, vals.len()),
                ));
            }
            let mut joints = vec![None; 21];
            for (j, m) in MAP.iter().enumerate() {
                if let Some(m) = m {
                    let (u, v, d) = (vals[3 * j], vals[3 * j + 1], vals[3 * j + 2]);
                    let p = k.camera_from_image(u as f32, v as f32, d as f32);
                    joints[*m] = Some([p[0] as f64, p[1] as f64, d]);
                }
            }
            let mut img_path = base.join(img);
            if !img_path.exists() && base.join("Depth").join(img).exists() {
                img_path = base.join("Depth").join(img);
            }
            let i = frames.len();
            truth.push(dataset_truth(i, i as f64 * 1000.0 / 30.0, joints));
            frames.push(img_path);
        }
        if frames.is_empty() {
            return Err(SeqError::invalid(&labels, "no frames listed"));
        }
        let mut meta = SequenceMeta::new(320, 240, k, 1.0, 30.0, "ICVL (Senz3D time-of-flight)");
        meta.frames = frames.len() as u64;
        Ok(IcvlReader { meta, frames, truth, scratch: Vec::new() })
    }
}

impl SequenceReader for IcvlReader {
    fn meta(&self) -> &SequenceMeta {
        &self.meta
    }
    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError> {
        let path = self.frames.get(i).ok_or(SeqError::OutOfRange { frame: i, frames: self.frames.len() })?;
        if !path.exists() {
            return Err(SeqError::MissingFrame { path: path.clone(), frame: i, frames: self.frames.len() });
        }
        let d = png_io::read_gray16(path, &mut out.raw, &mut self.scratch)?;
        if (d.width, d.height) != (320, 240) {
            return Err(SeqError::WrongSize { path: path.clone(), want_w: 320, want_h: 240, got_w: d.width, got_h: d.height });
        }
        out.width = d.width;
        out.height = d.height;
        out.scale_mm = 1.0;
        Ok(())
    }
    fn truth(&self, i: usize) -> Option<&FrameTruth> {
        self.truth.get(i)
    }
    fn has_truth(&self) -> bool {
        true
    }
    fn format_name(&self) -> &'static str {
        "ICVL"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_fixture_written_in_icvl_layout() {
        let dir = tempfile::tempdir().expect("tmp");
        fs::create_dir_all(dir.path().join("Depth/seq_a")).expect("mkdir");
        let mut depth = vec![0u16; 320 * 240];
        depth[120 * 320 + 160] = 350;
        png_io::write_gray16(&dir.path().join("Depth/seq_a/image_0000.png"), 320, 240, &depth, &mut Vec::new()).expect("png");
        let mut vals = String::new();
        for j in 0..16 {
            vals.push_str(&format!(" {} {} {}", 160 + j, 120, 350));
        }
        fs::write(dir.path().join("test_seq_a.txt"), format!("seq_a/image_0000.png{vals}\n")).expect("labels");
        assert_eq!(super::super::detect(dir.path()).expect("detect"), "icvl");
        let mut r = IcvlReader::open(dir.path()).expect("open");
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(0, &mut f).expect("frame");
        assert_eq!(f.mm(160, 120), 350.0);
        let j = r.truth(0).and_then(|t| t.hands[0].joints.clone()).expect("joints");
        // ICVL joint 15 (little tip, u = 175) → spec joint 20.
        let tip = j[20].expect("little tip");
        assert!((tip[0] - 15.0 * 350.0 / 241.42).abs() < 1e-3 && tip[2] == 350.0);
        assert!(j[0].is_none(), "ICVL has no wrist");
    }

    #[test]
    fn a_short_line_is_a_named_error() {
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("labels.txt");
        fs::write(&p, "a.png 1 2 3\n").expect("write");
        let e = IcvlReader::open(&p).err().expect("short").to_string();
        assert!(e.contains("labels.txt") && e.contains("line 1") && e.contains("48"), "{e}");
    }
}

//! NYU Hand Pose (Tompson et al. 2014): `depth_K_NNNNNNN.png` RGB images from Kinect v1
//! (640x480) with depth in mm as `green << 8 | blue`, and joints in `joint_data.mat`.
//! Rather than read MATLAB files, this reader takes a CSV export of the `joint_uvd` array
//! for the chosen camera, `joints.csv`, with a header line `frame,joint,u,v,d` and one row
//! per joint (frame from 0, NYU joint index 0..35, pixel u and v, depth in mm). To make it:
//!
//! ```text
//! octave --eval "load joint_data.mat; K=1; J=squeeze(joint_uvd(K,:,:,:)); f=fopen('joints.csv','w');
//!   fprintf(f,'frame,joint,u,v,d\n'); for i=1:size(J,1) for j=1:36
//!   fprintf(f,'%d,%d,%.3f,%.3f,%.3f\n',i-1,j-1,J(i,j,1),J(i,j,2),J(i,j,3)); end; end; fclose(f);"
//! ```
//!
//! NYU's 36 joints are six per finger (little, ring, middle, index, thumb), tip first, then
//! six for the palm. Only the five tips map onto the spec's joints; the rest stay `null`.
//! NYU tips are joint centres a few millimetres inside the fingertip.

use std::fs;
use std::path::{Path, PathBuf};

use super::{dataset_truth, list_dir};
use crate::depth::{png_io, DepthFrame, FrameTruth, Intrinsics, SeqError, SequenceMeta, SequenceReader};

pub struct NyuReader {
    meta: SequenceMeta,
    frames: Vec<PathBuf>,
    truth: Vec<FrameTruth>,
    rgb: Vec<u8>,
}

/// NYU joint → spec joint (tips only).
fn map_joint(j: usize) -> Option<usize> {
    match j {
        0 => Some(20),
        6 => Some(16),
        12 => Some(12),
        18 => Some(8),
        24 => Some(4),
        _ => None,
    }
}

impl NyuReader {
    /// `dir` holds `depth_K_*.png` for one camera K (the lowest K present is used).
    pub fn open(dir: &Path) -> Result<Self, SeqError> {
        let names: Vec<String> = list_dir(dir)?.into_iter().filter(|n| n.starts_with("depth_") && n.ends_with(".png")).collect();
        let cam = names
            .first()
            .and_then(|n| n.split('_').nth(1))
            .ok_or_else(|| SeqError::invalid(dir, "no depth_K_NNNNNNN.png files"))?
            .to_string();
        let prefix = format!("depth_{cam}_");
        let frames: Vec<PathBuf> = names.iter().filter(|n| n.starts_with(&prefix)).map(|n| dir.join(n)).collect();
        let k = Intrinsics::KINECT_640X480;
        let mut truth = Vec::new();
        let csv = dir.join("joints.csv");
        if csv.exists() {
            let text = fs::read_to_string(&csv).map_err(|e| SeqError::io(&csv, e))?;
            let mut joints: Vec<Vec<Option<[f64; 3]>>> = vec![vec![None; 21]; frames.len()];
            for (n, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || (n == 0 && line.starts_with("frame")) {
                    continue;
                }
                let f: Result<Vec<f64>, _> = line.split(',').map(|t| t.trim().parse::<f64>()).collect();
                let f = f.map_err(|_| SeqError::invalid(&csv, format!("line {}: expected frame,joint,u,v,d numbers", n + 1)))?;
                let [fr, j, u, v, d] = f[..] else {
                    return Err(SeqError::invalid(&csv, format!("line {}: {} fields, expected 5 (frame,joint,u,v,d)", n + 1, f.len())));
                };
                let (fr, j) = (fr as usize, j as usize);
                let slot = joints.get_mut(fr).ok_or_else(|| {
                    SeqError::invalid(&csv, format!("line {}: frame {fr} but there are {} depth PNGs", n + 1, frames.len()))
                })?;
                if let Some(m) = map_joint(j) {
                    let p = k.camera_from_image(u as f32, v as f32, d as f32);
                    slot[m] = Some([p[0] as f64, p[1] as f64, d]);
                }
            }
            truth = joints.into_iter().enumerate().map(|(i, j)| dataset_truth(i, i as f64 * 1000.0 / 30.0, j)).collect();
        }
        let mut meta = SequenceMeta::new(640, 480, k, 1.0, 30.0, format!("NYU Hand Pose, Kinect v1 camera {cam}"));
        meta.frames = frames.len() as u64;
        Ok(NyuReader { meta, frames, truth, rgb: Vec::new() })
    }
}

/// Unpack NYU's RGB encoding: depth = green << 8 | blue.
pub fn decode_rgb(rgb: &[u8], channels: usize, out: &mut Vec<u16>) {
    out.clear();
    out.extend(rgb.chunks_exact(channels).map(|p| ((p[1] as u16) << 8) | p[2] as u16));
}

impl SequenceReader for NyuReader {
    fn meta(&self) -> &SequenceMeta {
        &self.meta
    }
    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError> {
        let path = self.frames.get(i).ok_or(SeqError::OutOfRange { frame: i, frames: self.frames.len() })?;
        let (d, ch) = png_io::read_rgb8(path, &mut self.rgb)?;
        if (d.width, d.height) != (640, 480) {
            return Err(SeqError::WrongSize { path: path.clone(), want_w: 640, want_h: 480, got_w: d.width, got_h: d.height });
        }
        decode_rgb(&self.rgb, ch, &mut out.raw);
        out.width = d.width;
        out.height = d.height;
        out.scale_mm = 1.0;
        Ok(())
    }
    fn truth(&self, i: usize) -> Option<&FrameTruth> {
        self.truth.get(i)
    }
    fn has_truth(&self) -> bool {
        !self.truth.is_empty()
    }
    fn format_name(&self) -> &'static str {
        "NYU"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_fixture_written_in_nyu_layout() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut rgb = vec![0u8; 640 * 480 * 3];
        let o = (240 * 640 + 320) * 3;
        let d: u16 = 744;
        rgb[o] = 99; // red carries no depth
        rgb[o + 1] = (d >> 8) as u8;
        rgb[o + 2] = (d & 0xff) as u8;
        png_io::write_rgb8(&dir.path().join("depth_1_0000001.png"), 640, 480, &rgb).expect("png");
        fs::write(dir.path().join("joints.csv"), "frame,joint,u,v,d\n0,24,169.2,199.6,744.35\n0,30,300,300,760\n").expect("csv");
        assert_eq!(super::super::detect(dir.path()).expect("detect"), "nyu");
        let mut r = NyuReader::open(dir.path()).expect("open");
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(0, &mut f).expect("frame");
        assert_eq!(f.mm(320, 240), 744.0);
        let h = &r.truth(0).expect("truth").hands[0];
        let tip = h.joints.as_ref().and_then(|j| j[4]).expect("thumb tip");
        assert!((tip[0] - (169.2 - 320.0) * 744.35 / 588.03).abs() < 1e-2);
        assert_eq!(h.extended, Some([true, false, false, false, false]));
    }
}

//! The `touchless-seq/1` format (`shared/spec/sequence-format.md`, section 1; documented
//! for users in `docs/sequence-format.md`): a folder with `sequence.json`, `depth/NNNNNN.png`,
//! and optional `truth.jsonl`, `labels/NNNNNN.png` and `gestures.json`.
//!
//! The writer keeps the folder readable at every moment: each frame's PNG is written
//! before `sequence.json` is atomically rewritten with the new frame count, so a crash
//! leaves a valid sequence of every frame completed before it.

use std::fs::{self, File};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::png_io;
use super::{DepthFrame, FrameTruth, GestureLabel, Intrinsics, SeqError, SequenceReader};

pub const FORMAT: &str = "touchless-seq/1";

/// `sequence.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceMeta {
    pub format: String,
    pub width: u32,
    pub height: u32,
    pub intrinsics: Intrinsics,
    pub depth_scale_mm: f64,
    pub fps: f64,
    pub frames: u64,
    #[serde(default)]
    pub sensor: String,
    /// The sensor's range (mm, nearest and furthest reading it gives), when known. An optional
    /// field this project adds to `touchless-seq/1`; readers that do not know it ignore it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_mm: Option<[f32; 2]>,
}

impl SequenceMeta {
    pub fn new(width: u32, height: u32, intrinsics: Intrinsics, depth_scale_mm: f64, fps: f64, sensor: impl Into<String>) -> Self {
        SequenceMeta {
            format: FORMAT.into(),
            width,
            height,
            intrinsics,
            depth_scale_mm,
            fps,
            frames: 0,
            sensor: sensor.into(),
            range_mm: None,
        }
    }

    /// Check the fields' values (not the frames).
    pub fn validate(&self, path: &Path) -> Result<(), SeqError> {
        if self.format != FORMAT {
            return Err(SeqError::UnknownFormat { path: path.into(), found: self.format.clone() });
        }
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(SeqError::invalid(path, format!("image size {}x{} is not usable", self.width, self.height)));
        }
        if !self.intrinsics.is_valid() {
            return Err(SeqError::invalid(path, "intrinsics must be finite with positive fx and fy"));
        }
        if !(self.depth_scale_mm.is_finite() && self.depth_scale_mm > 0.0) {
            return Err(SeqError::invalid(path, format!("depth_scale_mm {} must be positive", self.depth_scale_mm)));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(SeqError::invalid(path, format!("fps {} must be positive", self.fps)));
        }
        if let Some([near, far]) = self.range_mm {
            if !(near.is_finite() && far.is_finite() && near >= 0.0 && far > near) {
                return Err(SeqError::invalid(path, format!("range_mm [{near}, {far}] must be 0 <= nearest < furthest")));
            }
        }
        Ok(())
    }

    /// The sensor's minimum range (mm): `range_mm` when given, else that of the sensor
    /// `sensor` names, if it is a known one ([`super::range::KNOWN`]).
    pub fn min_range_mm(&self) -> Option<f32> {
        match self.range_mm {
            Some([near, _]) => (near > 0.0).then_some(near),
            None => super::range::known_min_range_mm(&self.sensor),
        }
    }
}

pub fn depth_path(dir: &Path, i: usize) -> PathBuf {
    dir.join("depth").join(format!("{i:06}.png"))
}

pub fn labels_path(dir: &Path, i: usize) -> PathBuf {
    dir.join("labels").join(format!("{i:06}.png"))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SeqError> {
    let text = fs::read_to_string(path).map_err(|e| SeqError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| SeqError::Json { path: path.into(), line: e.line(), msg: e.to_string() })
}

/// Reader of a `touchless-seq/1` folder. Truth and gestures are loaded at open (they are
/// small); frames are decoded on demand.
pub struct SeqReader {
    dir: PathBuf,
    meta: SequenceMeta,
    truth: Vec<FrameTruth>,
    gestures: Option<Vec<GestureLabel>>,
    has_labels: bool,
    scratch: Vec<u8>,
}

impl SeqReader {
    pub fn open(dir: &Path) -> Result<Self, SeqError> {
        let meta_path = dir.join("sequence.json");
        let meta: SequenceMeta = read_json(&meta_path)?;
        meta.validate(&meta_path)?;
        let truth = read_truth(&dir.join("truth.jsonl"), meta.frames as usize)?;
        let gpath = dir.join("gestures.json");
        let gestures = if gpath.exists() {
            let g: Vec<GestureLabel> = read_json(&gpath)?;
            for (i, label) in g.iter().enumerate() {
                label.validate().map_err(|m| SeqError::invalid(&gpath, format!("entry {i}: {m}")))?;
            }
            Some(g)
        } else {
            None
        };
        let has_labels = dir.join("labels").is_dir();
        Ok(SeqReader { dir: dir.to_path_buf(), meta, truth, gestures, has_labels, scratch: Vec::new() })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Read `truth.jsonl` if present: one line per frame, in frame order, times increasing.
fn read_truth(path: &Path, frames: usize) -> Result<Vec<FrameTruth>, SeqError> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(SeqError::io(path, e)),
    };
    let mut out = Vec::with_capacity(frames);
    let mut prev: Option<f64> = None;
    for (n, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| SeqError::io(path, e))?;
        if line.trim().is_empty() {
            continue;
        }
        let t: FrameTruth =
            serde_json::from_str(&line).map_err(|e| SeqError::Json { path: path.into(), line: n + 1, msg: e.to_string() })?;
        if t.frame as usize != out.len() {
            return Err(SeqError::invalid(
                path,
                format!("line {}: frame {} where frame {} was expected (one line per frame, in order)", n + 1, t.frame, out.len()),
            ));
        }
        if !t.t_ms.is_finite() {
            return Err(SeqError::invalid(path, format!("line {}: t_ms is not a number", n + 1)));
        }
        if let Some(p) = prev {
            if t.t_ms <= p {
                return Err(SeqError::NonMonotonicTime { path: path.into(), frame: t.frame as usize, prev_ms: p, t_ms: t.t_ms });
            }
        }
        for h in &t.hands {
            if let Some(j) = &h.joints {
                if j.len() != 21 {
                    return Err(SeqError::invalid(path, format!("line {}: hand {} has {} joints, not 21", n + 1, h.id, j.len())));
                }
            }
        }
        prev = Some(t.t_ms);
        out.push(t);
    }
    if out.len() != frames {
        return Err(SeqError::invalid(path, format!("{} lines of truth for {} frames", out.len(), frames)));
    }
    Ok(out)
}

impl SequenceReader for SeqReader {
    fn meta(&self) -> &SequenceMeta {
        &self.meta
    }

    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError> {
        let frames = self.meta.frames as usize;
        if i >= frames {
            return Err(SeqError::OutOfRange { frame: i, frames });
        }
        let path = depth_path(&self.dir, i);
        if !path.exists() {
            return Err(SeqError::MissingFrame { path, frame: i, frames });
        }
        let d = png_io::read_gray16(&path, &mut out.raw, &mut self.scratch)?;
        if d.width != self.meta.width || d.height != self.meta.height {
            return Err(SeqError::WrongSize { path, want_w: self.meta.width, want_h: self.meta.height, got_w: d.width, got_h: d.height });
        }
        out.width = d.width;
        out.height = d.height;
        out.scale_mm = self.meta.depth_scale_mm as f32;
        Ok(())
    }

    fn truth(&self, i: usize) -> Option<&FrameTruth> {
        self.truth.get(i)
    }

    fn has_truth(&self) -> bool {
        !self.truth.is_empty()
    }

    fn gestures(&self) -> Option<&[GestureLabel]> {
        self.gestures.as_deref()
    }

    fn read_labels(&mut self, i: usize, out: &mut Vec<u8>) -> Result<bool, SeqError> {
        if !self.has_labels {
            return Ok(false);
        }
        let path = labels_path(&self.dir, i);
        if !path.exists() {
            return Err(SeqError::MissingFrame { path, frame: i, frames: self.meta.frames as usize });
        }
        let d = png_io::read_gray8(&path, out)?;
        if d.width != self.meta.width || d.height != self.meta.height {
            return Err(SeqError::WrongSize { path, want_w: self.meta.width, want_h: self.meta.height, got_w: d.width, got_h: d.height });
        }
        Ok(true)
    }

    fn format_name(&self) -> &'static str {
        FORMAT
    }
}

/// Writes a `touchless-seq/1` folder frame by frame.
pub struct SequenceWriter {
    dir: PathBuf,
    meta: SequenceMeta,
    truth: Option<BufWriter<File>>,
    scratch: Vec<u8>,
    last_t_ms: Option<f64>,
}

impl SequenceWriter {
    /// Create the folder (it may exist but must not already hold a sequence).
    pub fn create(dir: &Path, mut meta: SequenceMeta, with_truth: bool) -> Result<Self, SeqError> {
        meta.format = FORMAT.into();
        meta.frames = 0;
        let existing = dir.join("sequence.json");
        meta.validate(&existing)?;
        if existing.exists() {
            return Err(SeqError::invalid(&existing, "the folder already holds a sequence; choose another or remove it".to_string()));
        }
        fs::create_dir_all(dir.join("depth")).map_err(|e| SeqError::io(dir, e))?;
        let truth = if with_truth {
            let p = dir.join("truth.jsonl");
            Some(BufWriter::new(File::create(&p).map_err(|e| SeqError::io(&p, e))?))
        } else {
            None
        };
        let w = SequenceWriter { dir: dir.to_path_buf(), meta, truth, scratch: Vec::new(), last_t_ms: None };
        w.write_meta()?;
        Ok(w)
    }

    pub fn meta(&self) -> &SequenceMeta {
        &self.meta
    }

    fn write_meta(&self) -> Result<(), SeqError> {
        let path = self.dir.join("sequence.json");
        let tmp = self.dir.join(".sequence.json.tmp");
        let text = serde_json::to_string_pretty(&self.meta).map_err(|e| SeqError::invalid(&path, e.to_string()))?;
        fs::write(&tmp, text).map_err(|e| SeqError::io(&tmp, e))?;
        fs::rename(&tmp, &path).map_err(|e| SeqError::io(&path, e))
    }

    /// Append one frame: depth in raw units of `depth_scale_mm`, optional labels of the
    /// same size and optional truth (its `frame` is set to the frame index here).
    pub fn push(&mut self, depth: &[u16], labels: Option<&[u8]>, truth: Option<&FrameTruth>) -> Result<usize, SeqError> {
        let i = self.meta.frames as usize;
        let (w, h) = (self.meta.width, self.meta.height);
        let n = w as usize * h as usize;
        let path = depth_path(&self.dir, i);
        if depth.len() != n {
            return Err(SeqError::invalid(&path, format!("frame has {} pixels, the sequence is {w}x{h}", depth.len())));
        }
        png_io::write_gray16(&path, w, h, depth, &mut self.scratch)?;
        if let Some(l) = labels {
            let lp = labels_path(&self.dir, i);
            if l.len() != n {
                return Err(SeqError::invalid(&lp, format!("labels have {} pixels, the sequence is {w}x{h}", l.len())));
            }
            if i == 0 {
                fs::create_dir_all(self.dir.join("labels")).map_err(|e| SeqError::io(&self.dir, e))?;
            }
            png_io::write_gray8(&lp, w, h, l)?;
        }
        match (&mut self.truth, truth) {
            (Some(out), Some(t)) => {
                let tp = self.dir.join("truth.jsonl");
                if let Some(prev) = self.last_t_ms {
                    if t.t_ms <= prev {
                        return Err(SeqError::NonMonotonicTime { path: tp, frame: i, prev_ms: prev, t_ms: t.t_ms });
                    }
                }
                self.last_t_ms = Some(t.t_ms);
                let mut t = t.clone();
                t.frame = i as u64;
                serde_json::to_writer(&mut *out, &t).map_err(|e| SeqError::invalid(&tp, e.to_string()))?;
                out.write_all(b"\n").map_err(|e| SeqError::io(&tp, e))?;
                out.flush().map_err(|e| SeqError::io(&tp, e))?;
            }
            (Some(_), None) => {
                return Err(SeqError::invalid(
                    self.dir.join("truth.jsonl"),
                    format!("frame {i} has no truth but the sequence records truth"),
                ))
            }
            (None, _) => {}
        }
        self.meta.frames += 1;
        self.write_meta()?;
        Ok(i)
    }

    /// Write `gestures.json`.
    pub fn write_gestures(&self, gestures: &[GestureLabel]) -> Result<(), SeqError> {
        let path = self.dir.join("gestures.json");
        let text = serde_json::to_string_pretty(gestures).map_err(|e| SeqError::invalid(&path, e.to_string()))?;
        fs::write(&path, text).map_err(|e| SeqError::io(&path, e))
    }

    /// Flush everything; the folder is already valid before this.
    pub fn finish(mut self) -> Result<SequenceMeta, SeqError> {
        if let Some(t) = &mut self.truth {
            t.flush().map_err(|e| SeqError::io(self.dir.join("truth.jsonl"), e))?;
        }
        self.write_meta()?;
        Ok(self.meta)
    }
}

/// Decode every frame and label image and report the first problem. Used by `info`.
pub fn validate_all(reader: &mut dyn SequenceReader) -> Result<ValidationSummary, SeqError> {
    let meta = reader.meta().clone();
    let mut frame = DepthFrame::new(meta.width, meta.height, meta.depth_scale_mm as f32);
    let mut labels = Vec::new();
    let mut lo = f32::INFINITY;
    let mut hi = 0.0f32;
    let mut valid = 0usize;
    let mut with_labels = 0usize;
    let mut prev_t: Option<f64> = None;
    for i in 0..reader.len() {
        reader.read_frame(i, &mut frame)?;
        if let Some((a, b)) = frame.depth_range_mm() {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        valid += frame.valid_pixels();
        if reader.read_labels(i, &mut labels)? {
            with_labels += 1;
        }
        let t = reader.time_ms(i);
        if let Some(p) = prev_t {
            if t <= p {
                return Err(SeqError::NonMonotonicTime { path: PathBuf::from(format!("frame {i}")), frame: i, prev_ms: p, t_ms: t });
            }
        }
        prev_t = Some(t);
    }
    let n = reader.len().max(1);
    Ok(ValidationSummary {
        depth_range_mm: (hi > 0.0).then_some((lo, hi)),
        mean_valid_fraction: valid as f64 / (n * meta.width as usize * meta.height as usize) as f64,
        frames_with_labels: with_labels,
        duration_ms: reader.time_ms(reader.len().saturating_sub(1)),
    })
}

/// What `validate_all` measured.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationSummary {
    pub depth_range_mm: Option<(f32, f32)>,
    pub mean_valid_fraction: f64,
    pub frames_with_labels: usize,
    pub duration_ms: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::{HandTruth, Side};

    fn meta() -> SequenceMeta {
        SequenceMeta::new(8, 6, Intrinsics::TOF_320X240, 0.125, 30.0, "test")
    }

    fn truth(t: f64) -> FrameTruth {
        let mut joints = vec![None; 21];
        joints[crate::depth::truth::tip_joint(1)] = Some([1.5, -2.0, 400.25]);
        FrameTruth {
            frame: 99,
            t_ms: t,
            hands: vec![HandTruth {
                id: 4,
                side: Some(Side::Left),
                joints: Some(joints),
                extended: Some([true; 5]),
                visible_tips: Some([false; 5]),
                letter: Some("V".into()),
            }],
        }
    }

    #[test]
    fn round_trip_depth_labels_truth_gestures() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut w = SequenceWriter::create(dir.path(), meta(), true).expect("create");
        let depth: Vec<u16> = (0..48).map(|i| i * 1000).collect();
        let labels: Vec<u8> = (0..48).map(|i| (i % 18) as u8).collect();
        w.push(&depth, Some(&labels), Some(&truth(0.0))).expect("push");
        w.push(&depth, Some(&labels), Some(&truth(33.3))).expect("push");
        let g = vec![GestureLabel {
            kind: "zoom".into(),
            direction: Some("in".into()),
            shape: None,
            letter: None,
            hands: vec![0, 1],
            start_ms: 0.0,
            end_ms: 30.0,
        }];
        w.write_gestures(&g).expect("gestures");
        w.finish().expect("finish");

        let mut r = SeqReader::open(dir.path()).expect("open");
        assert_eq!(r.len(), 2);
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(1, &mut f).expect("frame");
        assert_eq!(f.raw, depth);
        assert_eq!(f.scale_mm, 0.125);
        let mut l = Vec::new();
        assert!(r.read_labels(0, &mut l).expect("labels"));
        assert_eq!(l, labels);
        let t = r.truth(1).expect("truth");
        assert_eq!(t.frame, 1);
        assert_eq!(t.hands[0].joints.as_ref().and_then(|j| j[8]), Some([1.5, -2.0, 400.25]));
        assert_eq!(r.time_ms(1), 33.3);
        assert_eq!(r.gestures(), Some(&g[..]));
    }

    #[test]
    fn a_crash_mid_write_leaves_a_readable_sequence() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut w = SequenceWriter::create(dir.path(), meta(), false).expect("create");
        w.push(&[7; 48], None, None).expect("push");
        w.push(&[8; 48], None, None).expect("push");
        std::mem::forget(w); // no finish(): as if the process died here
        let mut r = SeqReader::open(dir.path()).expect("open");
        assert_eq!(r.len(), 2);
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(1, &mut f).expect("frame");
        assert_eq!(f.raw[0], 8);
    }

    #[test]
    fn bad_input_names_the_file_and_the_problem() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut w = SequenceWriter::create(dir.path(), meta(), false).expect("create");
        for _ in 0..3 {
            w.push(&[1; 48], None, None).expect("push");
        }
        w.finish().expect("finish");
        // Truncated PNG.
        let p1 = depth_path(dir.path(), 1);
        let bytes = fs::read(&p1).expect("read");
        fs::write(&p1, &bytes[..bytes.len() / 2]).expect("write");
        // Missing frame.
        fs::remove_file(depth_path(dir.path(), 2)).expect("rm");
        let mut r = SeqReader::open(dir.path()).expect("open");
        let mut f = DepthFrame::new(1, 1, 1.0);
        r.read_frame(0, &mut f).expect("frame 0 is fine");
        let e = r.read_frame(1, &mut f).expect_err("truncated").to_string();
        assert!(e.contains("000001.png") && e.contains("PNG"), "{e}");
        let e = r.read_frame(2, &mut f).expect_err("missing").to_string();
        assert!(e.contains("000002.png") && e.contains("missing frame 2"), "{e}");
        // Wrong size.
        png_io::write_gray16(&depth_path(dir.path(), 2), 4, 4, &[0; 16], &mut Vec::new()).expect("write");
        let e = r.read_frame(2, &mut f).expect_err("size").to_string();
        assert!(e.contains("4x4") && e.contains("8x6"), "{e}");
        // Unknown version.
        let mp = dir.path().join("sequence.json");
        let text = fs::read_to_string(&mp).expect("read").replace("touchless-seq/1", "touchless-seq/9");
        fs::write(&mp, text).expect("write");
        let e = SeqReader::open(dir.path()).err().expect("version").to_string();
        assert!(e.contains("sequence.json") && e.contains("touchless-seq/9"), "{e}");
    }

    #[test]
    fn non_monotonic_time_is_refused() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut w = SequenceWriter::create(dir.path(), meta(), true).expect("create");
        w.push(&[1; 48], None, Some(&truth(10.0))).expect("push");
        let e = w.push(&[1; 48], None, Some(&truth(10.0))).expect_err("same time").to_string();
        assert!(e.contains("truth.jsonl") && e.contains("not after"), "{e}");
        // A file written by another tool with times going backwards.
        let lines =
            [serde_json::to_string(&FrameTruth { frame: 0, ..truth(5.0) }), serde_json::to_string(&FrameTruth { frame: 1, ..truth(4.0) })];
        let text: Vec<String> = lines.into_iter().map(|l| l.expect("json")).collect();
        fs::write(dir.path().join("truth.jsonl"), text.join("\n")).expect("write");
        let mut m = meta();
        m.frames = 2;
        fs::write(dir.path().join("sequence.json"), serde_json::to_string(&m).expect("json")).expect("write");
        let e = SeqReader::open(dir.path()).err().expect("backwards").to_string();
        assert!(e.contains("frame 1") && e.contains("not after"), "{e}");
    }

    #[test]
    fn the_sensor_range_is_read_when_given_and_looked_up_when_not() {
        // Without the optional field: written without it, and known from the description.
        let dir = tempfile::tempdir().expect("tmp");
        let mut m = meta();
        m.sensor = "Intel RealSense SR305".into();
        let mut w = SequenceWriter::create(dir.path(), m.clone(), false).expect("create");
        w.push(&[1; 48], None, None).expect("push");
        w.finish().expect("finish");
        let mp = dir.path().join("sequence.json");
        assert!(!fs::read_to_string(&mp).expect("read").contains("range_mm"));
        let r = SeqReader::open(dir.path()).expect("open");
        assert_eq!(r.meta().range_mm, None);
        assert_eq!(r.meta().min_range_mm(), Some(200.0));
        // Given, it wins over the description, and survives the round trip.
        m.range_mm = Some([120.0, 900.0]);
        m.frames = 1;
        fs::write(&mp, serde_json::to_string(&m).expect("json")).expect("write");
        let r = SeqReader::open(dir.path()).expect("open");
        assert_eq!(r.meta().min_range_mm(), Some(120.0));
        // An unknown sensor and no field: unknown.
        m.range_mm = None;
        m.sensor = "a camera".into();
        assert_eq!(m.min_range_mm(), None);
        // A range that is no range names the field.
        m.range_mm = Some([900.0, 120.0]);
        fs::write(&mp, serde_json::to_string(&m).expect("json")).expect("write");
        let e = SeqReader::open(dir.path()).err().expect("bad range").to_string();
        assert!(e.contains("sequence.json") && e.contains("range_mm"), "{e}");
    }
}

//! Live Intel RealSense capture through a small bundled bridge (`py/realsense_bridge.py`,
//! embedded in the binary and run as `python3 -c`): PyPI's `pyrealsense2` carries
//! librealsense, which Debian does not package. `realsense` opens the first camera;
//! `realsense:FILE.bag` plays a recording through librealsense itself. The bridge sends one
//! JSON line of stream metadata, then frames (f64 timestamp, u16 depth units) on its stdout.

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, ChildStdout, Command, Stdio};

use super::{Source, SourceError, SourceInfo};
use crate::depth::{DepthFrame, Intrinsics};

const BRIDGE: &str = include_str!("py/realsense_bridge.py");

#[derive(serde::Deserialize)]
struct Hello {
    width: u32,
    height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    depth_scale_mm: f64,
    fps: f64,
    device: String,
}

pub struct RealSenseSource {
    info: SourceInfo,
    child: Child,
    out: BufReader<ChildStdout>,
    buf: Vec<u8>,
    spec: String,
    t0: Option<f64>,
    frames: usize,
}

fn err(spec: &str, message: impl Into<String>) -> SourceError {
    SourceError::Open { spec: spec.into(), message: message.into() }
}

impl RealSenseSource {
    pub fn open(spec: &str) -> Result<Self, SourceError> {
        let file = spec.strip_prefix("realsense").map(|r| r.trim_start_matches(':')).filter(|r| !r.is_empty());
        let mut cmd = Command::new("python3");
        cmd.arg("-c").arg(BRIDGE).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
        if let Some(f) = file {
            if !std::path::Path::new(f).is_file() {
                return Err(err(spec, format!("{f}: no such .bag file")));
            }
            cmd.arg(f);
        }
        let mut child = cmd.spawn().map_err(|e| err(spec, format!("cannot run python3 for the RealSense bridge: {e}")))?;
        let stdout = child.stdout.take().ok_or_else(|| err(spec, "no bridge output"))?;
        let mut out = BufReader::new(stdout);
        let mut line = String::new();
        let n = out.read_line(&mut line).map_err(|e| err(spec, e.to_string()))?;
        if n == 0 {
            let mut msg = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut msg);
            }
            let _ = child.wait();
            return Err(err(spec, msg.trim().to_string()));
        }
        let h: Hello = serde_json::from_str(&line).map_err(|e| err(spec, format!("bad bridge header: {e}")))?;
        let info = SourceInfo {
            name: format!("{spec} ({})", h.device),
            width: h.width,
            height: h.height,
            fps: if h.fps > 0.0 { h.fps } else { 30.0 },
            intrinsics: Intrinsics { fx: h.fx, fy: h.fy, cx: h.cx, cy: h.cy },
            depth_scale_mm: h.depth_scale_mm,
            min_range_mm: crate::depth::range::known_min_range_mm(&h.device),
        };
        Ok(RealSenseSource { info, child, out, buf: Vec::new(), spec: spec.into(), t0: None, frames: 0 })
    }
}

impl Drop for RealSenseSource {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Source for RealSenseSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        let mut ts = [0u8; 8];
        match self.out.read_exact(&mut ts) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
            Err(e) => return Err(SourceError::Frame { spec: self.spec.clone(), frame: self.frames, message: e.to_string() }),
        }
        let (w, h) = (self.info.width, self.info.height);
        self.buf.resize(w as usize * h as usize * 2, 0);
        self.out.read_exact(&mut self.buf).map_err(|e| SourceError::Frame {
            spec: self.spec.clone(),
            frame: self.frames,
            message: format!("the bridge stopped mid-frame: {e}"),
        })?;
        out.reset(w, h, self.info.depth_scale_mm as f32);
        for (o, b) in out.raw.iter_mut().zip(self.buf.chunks_exact(2)) {
            *o = u16::from_le_bytes([b[0], b[1]]);
        }
        let t = f64::from_le_bytes(ts);
        let t0 = *self.t0.get_or_insert(t);
        self.frames += 1;
        Ok(Some(t - t0))
    }

    fn paced(&self) -> bool {
        false
    }
}

//! Where depth frames come from, for `touchless serve`, `record` and `track`. A [`Source`]
//! may fail, vanish and come back: its user reports the error, waits, and calls
//! [`Source::reopen`]. [`open`] maps a spec to a source:
//! - `synth:NAME` ([`synthetic`]): a built-in script rendered live, looping;
//! - `seq:DIR` (or any other reader spec of `touchless info`, [`recorded`]): a recorded
//!   sequence, replayed at its recorded rate, looping or not;
//! - live cameras, each loaded at run time, so the binary runs, and says clearly what is
//!   missing, on machines without the sensor's driver stack: [`freenect`] (Kinect v1 through
//!   libfreenect, Debian `libfreenect0.5`, and its replay mode `fakenect:DIR`; [`fakenect`]
//!   writes such recordings), [`openni2`] (OpenNI2 cameras and `.oni` playback, Debian
//!   `libopenni2-0`) and [`realsense`] (Intel RealSense live, or a `.bag` through
//!   librealsense, via a bundled pyrealsense2 bridge; `.bag` files are also read natively by
//!   `depth::datasets::realsense_bag`).

pub mod fakenect;
pub mod freenect;
pub mod kinect;
pub mod openni2;
pub mod realsense;
pub mod recorded;
pub mod synthetic;

pub use recorded::SeqSource;
pub use synthetic::SynthSource;

use crate::depth::{DepthFrame, Intrinsics};
use crate::synth::sensor::SensorKind;

#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error(
        "unknown source {spec:?}: expected synth:NAME[:SENSOR][@FPS], seq:DIR (or icvl:, msra:, nyu:), kinect[:INDEX], fakenect:DIR, openni2[:URI], realsense[:FILE.bag] or bag:FILE.bag"
    )]
    Unknown { spec: String },
    #[error("no built-in script {name:?} (see `touchless synth --list`)")]
    NoScript { name: String },
    #[error("{spec}: {message}")]
    Open { spec: String, message: String },
    /// A recorded sequence that cannot be opened (the message names its file).
    #[error("{0}")]
    Sequence(String),
    #[error("{spec}: frame {frame}: {message}")]
    Frame { spec: String, frame: usize, message: String },
}

/// What a source tells its clients about itself.
#[derive(Debug, Clone)]
pub struct SourceInfo {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    pub intrinsics: Intrinsics,
    pub depth_scale_mm: f64,
    /// The sensor's minimum range (mm), when known ([`crate::depth::range`]).
    pub min_range_mm: Option<f32>,
}

impl SourceInfo {
    /// The description of a recorded or rendered sequence.
    pub fn from_meta(name: &str, m: &crate::depth::SequenceMeta) -> Self {
        SourceInfo {
            name: name.into(),
            width: m.width,
            height: m.height,
            fps: m.fps,
            intrinsics: m.intrinsics,
            depth_scale_mm: m.depth_scale_mm,
            min_range_mm: m.min_range_mm(),
        }
    }
}

pub trait Source: Send {
    fn info(&self) -> &SourceInfo;
    /// The next frame into `out` and its time (ms); `Ok(None)` when a non-looping source ends.
    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError>;
    /// Try to open the device or file again after an error.
    fn reopen(&mut self) -> Result<(), SourceError> {
        Ok(())
    }
    /// Recorded and synthetic sources are played at their frame rate; live ones deliver
    /// frames as they come.
    fn paced(&self) -> bool {
        true
    }
}

pub fn open(spec: &str, looping: bool) -> Result<Box<dyn Source>, SourceError> {
    if let Some(rest) = spec.strip_prefix("synth:") {
        // synth:NAME[:SENSOR][@FPS]
        let (rest, fps) = match rest.split_once('@') {
            Some((r, f)) => (
                r,
                Some(f.parse::<f64>().ok().filter(|f| *f > 0.0 && *f <= 1000.0).ok_or_else(|| SourceError::Unknown { spec: spec.into() })?),
            ),
            None => (rest, None),
        };
        let (name, sensor) = rest.split_once(':').unwrap_or((rest, "tof"));
        let kind = match sensor {
            "tof" => SensorKind::Tof,
            "kinect" => SensorKind::Kinect,
            "clean" => SensorKind::Clean,
            _ => return Err(SourceError::Unknown { spec: spec.into() }),
        };
        return Ok(Box::new(SynthSource::new(spec, name, kind, fps)?));
    }
    if spec == "kinect" || spec.starts_with("kinect:") || spec.starts_with("fakenect:") {
        return Ok(Box::new(freenect::FreenectSource::open(spec)?));
    }
    if spec == "realsense" || spec.starts_with("realsense:") {
        return Ok(Box::new(realsense::RealSenseSource::open(spec)?));
    }
    if spec == "openni2" || spec.starts_with("openni2:") {
        return Ok(Box::new(openni2::OpenNi2Source::open(spec)?));
    }
    if ["seq:", "icvl:", "msra:", "nyu:", "bag:"].iter().any(|p| spec.starts_with(p)) {
        return Ok(Box::new(SeqSource::new(spec, looping)?));
    }
    Err(SourceError::Unknown { spec: spec.into() })
}

/// A live camera that is not there yet: opening is retried on every `next` (the runner waits
/// between tries), and once it opens, frames flow. Lets `touchless serve` start before the
/// camera is plugged in; its state shows as `error` in `/api/status` until then.
pub struct Pending {
    spec: String,
    info: SourceInfo,
    inner: Option<Box<dyn Source>>,
}

impl Pending {
    pub fn new(spec: &str, first_error: &SourceError) -> Self {
        tracing::warn!("{first_error}; waiting for it to appear");
        Pending {
            spec: spec.into(),
            info: SourceInfo {
                name: spec.into(),
                width: 0,
                height: 0,
                fps: 30.0,
                intrinsics: crate::depth::Intrinsics::KINECT_640X480,
                depth_scale_mm: 1.0,
                min_range_mm: None,
            },
            inner: None,
        }
    }
}

impl Source for Pending {
    fn info(&self) -> &SourceInfo {
        self.inner.as_ref().map_or(&self.info, |s| s.info())
    }
    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        if self.inner.is_none() {
            self.inner = Some(open(&self.spec, false)?);
        }
        match self.inner.as_mut() {
            Some(s) => s.next(out),
            None => Ok(None),
        }
    }
    fn reopen(&mut self) -> Result<(), SourceError> {
        match self.inner.as_mut() {
            Some(s) => s.reopen(),
            None => Ok(()),
        }
    }
    fn paced(&self) -> bool {
        self.inner.as_ref().is_some_and(|s| s.paced())
    }
}

/// Whether a spec names a live camera (which may be plugged in later).
pub fn is_live(spec: &str) -> bool {
    ["kinect", "openni2", "realsense"].iter().any(|p| spec == *p || spec.starts_with(&format!("{p}:")))
}

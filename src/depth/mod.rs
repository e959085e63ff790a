//! Depth: frames, intrinsics and recorded sequences.
//!
//! `DepthFrame` holds raw sensor units (`u16`, 0 = no reading) and the scale that turns them
//! into millimetres along the optical axis. `Intrinsics` is the pinhole model that maps
//! between `point_in_image` (pixels, integer coordinates are pixel centres) and
//! `point_in_camera` (millimetres, x right, y down, z forward).
//!
//! Readers: [`seq`] (`touchless-seq/1`, the project's own format), [`datasets`] (ICVL, MSRA
//! 2015, NYU). [`open`] picks the reader from what is on disk.
//! Cost: reading a frame decodes one PNG (or one `.bin`); frames are decoded into the
//! caller's `DepthFrame`, which keeps its buffer between frames.

pub mod datasets;
pub mod error;
pub mod png_io;
pub mod range;
pub mod seq;
pub mod truth;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use error::SeqError;
pub use seq::{SequenceMeta, SequenceWriter};
pub use truth::{FrameTruth, GestureLabel, HandTruth, Side};

/// Pinhole intrinsics in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// The ICVL / Senz3D time-of-flight camera at 320x240.
    pub const TOF_320X240: Intrinsics = Intrinsics { fx: 241.42, fy: 241.42, cx: 160.0, cy: 120.0 };
    /// Kinect v1 depth camera at 640x480 (NYU calibration).
    pub const KINECT_640X480: Intrinsics = Intrinsics { fx: 588.03, fy: 587.07, cx: 320.0, cy: 240.0 };

    /// `point_in_camera` (mm) → `point_in_image` (px). `None` behind the camera.
    #[inline]
    pub fn image_from_camera(&self, p: [f32; 3]) -> Option<[f32; 2]> {
        if p[2].is_nan() || p[2] <= 1e-3 {
            return None;
        }
        Some([(p[0] as f64 * self.fx / p[2] as f64 + self.cx) as f32, (p[1] as f64 * self.fy / p[2] as f64 + self.cy) as f32])
    }

    /// Pixel `(u, v)` with depth `z_mm` → `point_in_camera` (mm).
    #[inline]
    pub fn camera_from_image(&self, u: f32, v: f32, z_mm: f32) -> [f32; 3] {
        [((u as f64 - self.cx) * z_mm as f64 / self.fx) as f32, ((v as f64 - self.cy) * z_mm as f64 / self.fy) as f32, z_mm]
    }

    pub fn is_valid(&self) -> bool {
        [self.fx, self.fy, self.cx, self.cy].iter().all(|v| v.is_finite()) && self.fx > 0.0 && self.fy > 0.0
    }
}

/// One depth image in raw sensor units.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthFrame {
    pub width: u32,
    pub height: u32,
    /// Row-major raw values; 0 = no reading.
    pub raw: Vec<u16>,
    /// Millimetres per raw unit.
    pub scale_mm: f32,
}

impl DepthFrame {
    pub fn new(width: u32, height: u32, scale_mm: f32) -> Self {
        DepthFrame { width, height, raw: vec![0; width as usize * height as usize], scale_mm }
    }

    /// Resize (keeping capacity) and zero the frame.
    pub fn reset(&mut self, width: u32, height: u32, scale_mm: f32) {
        self.width = width;
        self.height = height;
        self.scale_mm = scale_mm;
        self.raw.clear();
        self.raw.resize(width as usize * height as usize, 0);
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// Depth in millimetres at `(u, v)`; 0 where there is no reading or outside the image.
    #[inline]
    pub fn mm(&self, u: u32, v: u32) -> f32 {
        if u >= self.width || v >= self.height {
            return 0.0;
        }
        self.raw.get((v * self.width + u) as usize).map_or(0.0, |&r| r as f32 * self.scale_mm)
    }

    /// Minimum and maximum valid depth in millimetres, if any pixel has a reading.
    pub fn depth_range_mm(&self) -> Option<(f32, f32)> {
        let mut lo = u16::MAX;
        let mut hi = 0u16;
        for &r in &self.raw {
            if r != 0 {
                lo = lo.min(r);
                hi = hi.max(r);
            }
        }
        (hi != 0).then_some((lo as f32 * self.scale_mm, hi as f32 * self.scale_mm))
    }

    pub fn valid_pixels(&self) -> usize {
        self.raw.iter().filter(|&&r| r != 0).count()
    }

    /// The frame's depth in millimetres, by pixel index. A scale that is not a positive
    /// number is taken as 1 mm per unit, so no reading becomes NaN or negative.
    #[inline]
    pub fn depth_mm(&self) -> DepthMm<'_> {
        let scale = if self.scale_mm.is_finite() && self.scale_mm > 0.0 { self.scale_mm } else { 1.0 };
        DepthMm { raw: &self.raw, scale }
    }
}

/// A frame's depth in millimetres, converted where it is read: the per-frame path reads a
/// few thousand of a frame's pixels (the segmentation lattice, windows around the tips), so
/// it never converts the whole image.
#[derive(Debug, Clone, Copy)]
pub struct DepthMm<'a> {
    raw: &'a [u16],
    scale: f32,
}

impl<'a> DepthMm<'a> {
    /// Number of pixels.
    #[inline]
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// Millimetres per raw unit.
    #[inline]
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The raw values, row-major.
    #[inline]
    pub fn raw(&self) -> &'a [u16] {
        self.raw
    }

    /// Depth of pixel `i` in mm (0 = no reading). Panics if `i` is out of range, like an index.
    #[inline]
    pub fn at(&self, i: usize) -> f32 {
        self.raw[i] as f32 * self.scale
    }
}

/// Anything that yields depth frames with metadata: a recorded sequence of any supported
/// format. Live sources come later and share the frame type.
pub trait SequenceReader: Send {
    fn meta(&self) -> &SequenceMeta;
    /// Number of frames.
    fn len(&self) -> usize {
        self.meta().frames as usize
    }
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Decode frame `i` into `out`, reusing its buffer.
    fn read_frame(&mut self, i: usize, out: &mut DepthFrame) -> Result<(), SeqError>;
    /// Ground truth of frame `i`, if the sequence has any.
    fn truth(&self, i: usize) -> Option<&FrameTruth>;
    /// Whether any ground truth is present.
    fn has_truth(&self) -> bool;
    /// Time of frame `i` in milliseconds.
    fn time_ms(&self, i: usize) -> f64 {
        self.truth(i).map(|t| t.t_ms).unwrap_or(i as f64 * 1000.0 / self.meta().fps)
    }
    /// Labelled gesture intervals, if the sequence has them.
    fn gestures(&self) -> Option<&[GestureLabel]> {
        None
    }
    /// Part labels of frame `i` into `out` (same size as depth), if present.
    fn read_labels(&mut self, _i: usize, _out: &mut Vec<u8>) -> Result<bool, SeqError> {
        Ok(false)
    }
    /// Short name of the format, for `touchless info`.
    fn format_name(&self) -> &'static str;
}

/// Open a sequence of any supported format: a `touchless-seq/1` folder, an ICVL labels file
/// or folder, an MSRA 2015 gesture folder, an NYU folder or a RealSense `.bag`. A
/// `FORMAT:PATH` prefix (`seq:`, `icvl:`, `msra:`, `nyu:`, `bag:`) forces the format.
pub fn open(spec: &str) -> Result<Box<dyn SequenceReader>, SeqError> {
    let (forced, path) = match spec.split_once(':') {
        Some((f @ ("seq" | "icvl" | "msra" | "nyu" | "bag"), p)) => (Some(f), p),
        _ => (None, spec),
    };
    let path = Path::new(path);
    let kind = match forced {
        Some(f) => f,
        None => datasets::detect(path)?,
    };
    Ok(match kind {
        "seq" => Box::new(seq::SeqReader::open(path)?),
        "icvl" => Box::new(datasets::icvl::IcvlReader::open(path)?),
        "msra" => Box::new(datasets::msra::MsraReader::open(path)?),
        "bag" => Box::new(datasets::realsense_bag::BagReader::open(path)?),
        _ => Box::new(datasets::nyu::NyuReader::open(path)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_projection_round_trips() {
        let k = Intrinsics::TOF_320X240;
        let p = k.camera_from_image(37.5, 200.25, 480.0);
        let q = k.image_from_camera(p).expect("in front");
        assert!((q[0] - 37.5).abs() < 1e-3 && (q[1] - 200.25).abs() < 1e-3);
        assert!(k.image_from_camera([0.0, 0.0, -5.0]).is_none());
    }

    #[test]
    fn depth_range_skips_holes() {
        let mut f = DepthFrame::new(4, 1, 0.125);
        f.raw = vec![0, 8000, 4000, 0];
        assert_eq!(f.depth_range_mm(), Some((500.0, 1000.0)));
        assert_eq!(f.mm(1, 0), 1000.0);
        assert_eq!(f.mm(9, 0), 0.0);
    }
}

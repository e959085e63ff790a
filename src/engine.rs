//! The engine: one depth frame in, tracked hands out. Wires the stages in frame order —
//! [`crate::segment`] → [`crate::fingertips`] (per hand) → [`crate::track`] — and times
//! each one.
//!
//! Cost budget (issue target): ≤ 0.25 ms per hand per frame at 320x240 on one core, four
//! hands at 640x480 within 2 ms. Allocates nothing after warm-up: every stage writes into
//! buffers it or the caller keeps.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::depth::{DepthFrame, Intrinsics};
use crate::fingertips::{reject, Detector, FingertipConfig, HandObservation};
use crate::segment::{SegmentConfig, Segmentation, Segmenter};
use crate::track::users::Users;
use crate::track::{TrackConfig, TrackedFrame, Tracker};

/// Everything the engine can be told (the configuration file's `[segment]`,
/// `[fingertips]` and `[track]` tables).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EngineConfig {
    pub segment: SegmentConfig,
    pub fingertips: FingertipConfig,
    pub track: TrackConfig,
    /// The gesture layer's thresholds (`[gestures.swipe]`, ...), read by [`crate::pipeline`].
    pub gestures: touchless_gestures::GestureConfig,
}

impl EngineConfig {
    /// Parse a TOML configuration; unknown keys and bad values are refused with the key's
    /// name.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let c: EngineConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate()?;
        Ok(c)
    }

    /// This configuration for a source whose sensor gives no reading nearer than
    /// `min_range_mm`: sets `fingertips.sensor_min_mm` where the configuration leaves it 0.
    pub fn for_sensor(mut self, min_range_mm: Option<f32>) -> Self {
        if self.fingertips.sensor_min_mm <= 0.0 {
            self.fingertips.sensor_min_mm = min_range_mm.filter(|v| v.is_finite() && *v > 0.0).unwrap_or(0.0);
        }
        self
    }

    pub fn validate(&self) -> Result<(), String> {
        self.segment.validate()?;
        self.fingertips.validate()?;
        self.track.validate()?;
        self.gestures.validate()
    }
}

/// Hand observations per frame the engine reserves room for (blobs × arms).
pub const MAX_OBSERVATIONS: usize = 32;

/// Time spent per stage in the last frame (ns).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    pub segment_ns: u64,
    /// Sum over hands.
    pub fingertips_ns: u64,
    pub split_ns: u64,
    pub geodesic_ns: u64,
    pub reject_ns: u64,
    pub track_ns: u64,
    pub total_ns: u64,
    pub hands: u32,
}

/// The per-frame pipeline with all its scratch memory.
pub struct Engine {
    pub config: EngineConfig,
    segmenter: Segmenter,
    detector: Detector,
    tracker: Tracker,
    users: Users,
    segmentation: Segmentation,
    observations: Vec<HandObservation>,
    n_obs: usize,
    pub times: StageTimes,
}

impl Engine {
    pub fn new(config: EngineConfig) -> Self {
        Engine {
            config,
            segmenter: Segmenter::new(config.segment),
            detector: Detector::new(config.fingertips),
            tracker: Tracker::new(config.track),
            users: Users::default(),
            segmentation: Segmentation::default(),
            observations: (0..MAX_OBSERVATIONS).map(|_| HandObservation::with_capacity()).collect(),
            n_obs: 0,
            times: StageTimes::default(),
        }
    }

    /// Judge hands by the sensor's minimum range `mm` (0: unknown) from now on: for a source
    /// that learns its sensor only once its device opens.
    pub fn set_sensor_min_mm(&mut self, mm: f32) {
        self.config.fingertips.sensor_min_mm = mm;
        self.detector.config.sensor_min_mm = mm;
    }

    /// Forget temporal state (a new sequence or a source that restarted).
    pub fn reset(&mut self) {
        self.segmenter.reset();
        self.tracker.reset();
        self.users.reset();
    }

    /// Process one frame taken at `t_ms`.
    pub fn process(&mut self, frame: &DepthFrame, k: &Intrinsics, t_ms: f64, out: &mut TrackedFrame) {
        let t0 = Instant::now();
        self.segmenter.run(frame, k, &mut self.segmentation);
        let t1 = Instant::now();
        let nb = self.segmentation.blobs.len();
        let mut times = StageTimes { segment_ns: (t1 - t0).as_nanos() as u64, ..Default::default() };
        self.n_obs = 0;
        for b in 0..nb {
            let blob = self.segmentation.blobs[b];
            self.detector.run(&self.segmentation, frame.depth_mm(), k, &blob, &mut self.observations, &mut self.n_obs);
            times.split_ns += self.detector.last_ns[0];
            times.geodesic_ns += self.detector.last_ns[1];
            times.reject_ns += self.detector.last_ns[2];
        }
        reject::one_tip_per_point(&mut self.observations[..self.n_obs], self.config.fingertips.cross_hand_merge_mm);
        times.hands = self.n_obs as u32;
        let t2 = Instant::now();
        self.tracker.update(t_ms, &self.observations[..self.n_obs], k, out);
        self.users.assign(out);
        let t3 = Instant::now();
        times.fingertips_ns = (t2 - t1).as_nanos() as u64;
        times.track_ns = (t3 - t2).as_nanos() as u64;
        times.total_ns = (t3 - t0).as_nanos() as u64;
        self.times = times;
    }

    /// This frame's per-hand observations (before tracking).
    pub fn observations(&self) -> &[HandObservation] {
        &self.observations[..self.n_obs]
    }

    pub fn segmentation(&self) -> &Segmentation {
        &self.segmentation
    }

    /// Filters reset since the start because their state stopped being finite.
    pub fn filter_resets(&self) -> u64 {
        self.tracker.resets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensor_range_fills_only_what_the_configuration_leaves_open() {
        assert_eq!(EngineConfig::default().for_sensor(Some(150.0)).fingertips.sensor_min_mm, 150.0);
        assert_eq!(EngineConfig::default().for_sensor(None).fingertips.sensor_min_mm, 0.0);
        assert_eq!(EngineConfig::default().for_sensor(Some(f32::NAN)).fingertips.sensor_min_mm, 0.0);
        let set = EngineConfig::from_toml("[fingertips]\nsensor_min_mm = 200.0\n").expect("config");
        assert_eq!(set.for_sensor(Some(150.0)).fingertips.sensor_min_mm, 200.0);
    }

    #[test]
    fn a_range_learnt_later_reaches_the_detector() {
        let mut e = Engine::new(EngineConfig::default());
        e.set_sensor_min_mm(200.0);
        assert_eq!((e.config.fingertips.sensor_min_mm, e.detector.config.sensor_min_mm), (200.0, 200.0));
    }
}

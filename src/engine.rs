//! The engine: one depth frame in, tracked hands out. Runs the stages in frame order —
//! [`crate::segment`] → [`crate::fingertips`] (per hand, into [`HandEstimate`]s) → hand
//! parts and letters ([`crate::forest::stage`]) → hand association
//! ([`crate::track::hands`], and users) → tip smoothing ([`crate::track::tips`]) — and
//! times each one ([`Stage`]). A new stage reads and fills the estimates before
//! association, and adds its [`Stage`].
//!
//! Cost budget: ≤ 0.25 ms per hand per frame at 320x240 on one core, four hands at 640x480
//! within 2 ms. The forest stage does not fit the per-hand budget yet (it about doubles a
//! hand's cost; README); the four-hand budget holds. Allocates nothing after warm-up:
//! every stage writes into buffers it or the caller keeps.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::depth::{DepthFrame, Intrinsics};
use crate::estimate::HandEstimate;
use crate::fingertips::{reject, Detector, FingertipConfig, HandObservation};
use crate::forest::stage::{ForestConfig, PartStage};
use crate::forest::Forest;
use crate::segment::{SegmentConfig, Segmentation, Segmenter};
use crate::track::hands::HandTracker;
use crate::track::tips::TipTracker;
use crate::track::users::Users;
use crate::track::{TrackConfig, TrackedFrame};

/// Everything the engine can be told (the configuration file's `[segment]`,
/// `[fingertips]`, `[forest]` and `[track]` tables).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EngineConfig {
    pub segment: SegmentConfig,
    pub fingertips: FingertipConfig,
    pub forest: ForestConfig,
    pub track: TrackConfig,
    /// The gesture layer's thresholds (`[gestures.swipe]`, ...), read by [`crate::pipeline`].
    pub gestures: touchless_gestures::GestureConfig,
}

impl EngineConfig {
    /// Parse a TOML configuration once into checked settings; unknown keys and bad values
    /// are refused with the key's name (and the value).
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let c: EngineConfig = toml::from_str(text).map_err(|e| ConfigError::parse(text, &e))?;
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

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.segment.validate()?;
        self.fingertips.validate()?;
        self.forest.validate()?;
        self.track.validate()?;
        self.gestures.validate().map_err(ConfigError::Gestures)
    }
}

pub use crate::estimate::MAX_OBSERVATIONS;

/// A stage of the engine, as its times are reported. `Split`, `Geodesic` and `Reject` are
/// parts of `Fingertips`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    Segment,
    Fingertips,
    /// The fingertip stage's working grid, palm and forearm split.
    Split,
    /// The fingertip stage's geodesic extrema.
    Geodesic,
    /// The fingertip stage's rejection and refinement.
    Reject,
    /// Hand-part labels and letter votes (the forest).
    Parts,
    /// Hand association and users.
    Associate,
    /// Tip tracks and smoothing.
    Smooth,
}

impl Stage {
    pub const COUNT: usize = 8;
    pub const ALL: [Stage; Stage::COUNT] =
        [Stage::Segment, Stage::Fingertips, Stage::Split, Stage::Geodesic, Stage::Reject, Stage::Parts, Stage::Associate, Stage::Smooth];

    /// The stage this one is a part of.
    pub const fn part_of(self) -> Option<Stage> {
        match self {
            Stage::Split | Stage::Geodesic | Stage::Reject => Some(Stage::Fingertips),
            _ => None,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Stage::Segment => "segment",
            Stage::Fingertips => "fingertips",
            Stage::Split => "split",
            Stage::Geodesic => "geodesic",
            Stage::Reject => "reject",
            Stage::Parts => "parts",
            Stage::Associate => "associate",
            Stage::Smooth => "smooth",
        }
    }
}

/// Time spent per stage in the last frame (ns).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    ns: [u64; Stage::COUNT],
    pub total_ns: u64,
    /// Hands the fingertip stage found.
    pub hands: u32,
}

impl StageTimes {
    /// One stage's time (ns; summed over hands for the per-hand stages).
    pub fn get(&self, stage: Stage) -> u64 {
        self.ns[stage as usize]
    }
    fn add(&mut self, stage: Stage, ns: u64) {
        self.ns[stage as usize] += ns;
    }
}

/// Nanoseconds from `a` to `b`.
fn ns(a: Instant, b: Instant) -> u64 {
    (b - a).as_nanos() as u64
}

/// The per-frame pipeline with all its scratch memory.
pub struct Engine {
    pub config: EngineConfig,
    segmenter: Segmenter,
    detector: Detector,
    parts: PartStage,
    hands: HandTracker,
    users: Users,
    tips: TipTracker,
    segmentation: Segmentation,
    observations: Vec<HandObservation>,
    n_obs: usize,
    /// The blob each observation came from.
    blob_of: [u16; MAX_OBSERVATIONS],
    pub times: StageTimes,
}

impl Engine {
    pub fn new(config: EngineConfig) -> Self {
        let parts = PartStage::new(config.forest);
        let mut detector = Detector::new(config.fingertips);
        detector.set_forest(parts.shared());
        Engine {
            config,
            segmenter: Segmenter::new(config.segment),
            detector,
            parts,
            hands: HandTracker::new(config.track),
            users: Users::default(),
            tips: TipTracker::new(config.track),
            segmentation: Segmentation::default(),
            observations: (0..MAX_OBSERVATIONS)
                .map(|_| {
                    let mut o = HandObservation::with_capacity();
                    o.hand.parts.reserve(PartStage::capacity(&config.forest));
                    o
                })
                .collect(),
            n_obs: 0,
            blob_of: [0; MAX_OBSERVATIONS],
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
        self.hands.reset();
        self.tips.reset();
        self.users.reset();
    }

    /// Process one frame taken at `t_ms`.
    pub fn process(&mut self, frame: &DepthFrame, k: &Intrinsics, t_ms: f64, out: &mut TrackedFrame) {
        let mut times = StageTimes::default();
        let t0 = Instant::now();
        self.segmenter.run(frame, k, &mut self.segmentation);
        let t1 = Instant::now();
        times.add(Stage::Segment, ns(t0, t1));
        self.detect(frame, k, &mut times);
        let t2 = Instant::now();
        times.add(Stage::Fingertips, ns(t1, t2));
        let obs = &mut self.observations[..self.n_obs];
        self.parts.run(&self.segmentation, frame, k, obs, &self.blob_of[..self.n_obs]);
        let t3 = Instant::now();
        times.add(Stage::Parts, ns(t2, t3));
        let obs = &self.observations[..self.n_obs];
        self.hands.update(t_ms, obs, k, out);
        self.users.assign(out);
        let t4 = Instant::now();
        times.add(Stage::Associate, ns(t3, t4));
        self.tips.update(self.hands.dt(), self.hands.live(), obs, k, out);
        let t5 = Instant::now();
        times.add(Stage::Smooth, ns(t4, t5));
        times.total_ns = ns(t0, t5);
        self.times = times;
    }

    /// The fingertip stage over every blob, then one tip per point across hands.
    fn detect(&mut self, frame: &DepthFrame, k: &Intrinsics, times: &mut StageTimes) {
        self.n_obs = 0;
        for b in 0..self.segmentation.blobs.len() {
            let blob = self.segmentation.blobs[b];
            let first = self.n_obs;
            self.detector.run(&self.segmentation, frame.depth_mm(), k, &blob, &mut self.observations, &mut self.n_obs);
            self.blob_of[first..self.n_obs].fill(b as u16);
            for (stage, ns) in [Stage::Split, Stage::Geodesic, Stage::Reject].into_iter().zip(self.detector.last_ns) {
                times.add(stage, ns);
            }
        }
        reject::one_tip_per_point(&mut self.observations[..self.n_obs], self.config.fingertips.cross_hand_merge_mm);
        times.hands = self.n_obs as u32;
    }

    /// Label hands with `forest` instead of the shipped model (when `[forest]` is enabled).
    pub fn set_forest(&mut self, forest: std::sync::Arc<Forest>) {
        self.parts.set_forest(forest);
        self.detector.set_forest(self.parts.shared());
    }

    /// The forest labelling hands, if any.
    pub fn forest(&self) -> Option<&Forest> {
        self.parts.forest()
    }

    /// This frame's per-hand observations (before tracking).
    pub fn observations(&self) -> &[HandObservation] {
        &self.observations[..self.n_obs]
    }

    /// This frame's per-hand estimates.
    pub fn estimates(&self) -> impl Iterator<Item = &HandEstimate> {
        self.observations().iter().map(|o| &o.hand)
    }

    pub fn segmentation(&self) -> &Segmentation {
        &self.segmentation
    }

    /// Filters reset since the start because their state stopped being finite.
    pub fn filter_resets(&self) -> u64 {
        self.hands.resets + self.tips.resets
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

//! Tracking (thesis §3.4.1): hands and fingertips across frames, with stable ids, in two
//! stages the engine runs apart:
//! - [`hands`], association, right after detection: each hand's palm filter is predicted
//!   and paired with the observed palms ([`assign`], gated), so every estimate gets its
//!   hand's id (and [`users`] its user) before the stages that start from that hand's last
//!   state;
//! - [`tips`], smoothing, last: each hand's bank of 3D constant-velocity Kalman filters, one
//!   per fingertip, and an optional One Euro filter on the reported positions.
//!
//! Unmatched detections start tracks; unmatched tracks are updated blind (predicted only)
//! until `tip_max_misses`, then removed; hands likewise survive short occlusions. A filter
//! whose state stops being finite is reset and counted. [`Tracker`] runs both stages back to
//! back, for callers with no stage between them.
//!
//! Cost: O(hands · tips!) at most 120 permutations per hand. No allocation after warm-up
//! (hand and tip slots are pooled).

pub mod assign;
pub mod hands;
pub mod kalman;
pub mod one_euro;
pub mod tips;
pub mod users;

use serde::{Deserialize, Serialize};

use crate::config::{positive, ConfigError};
use crate::depth::Intrinsics;
use crate::estimate::{HandEstimate, HandFacts, Joints, Letter};
use hands::HandTracker;
use one_euro::OneEuroConfig;
use tips::TipTracker;

/// Capacity reserved for hand tracks (observed and blind) and tip tracks per hand, so the
/// tracker does not allocate once running; beyond these the oldest tracks are dropped.
pub const MAX_HAND_TRACKS: usize = 64;
pub const MAX_TIP_TRACKS: usize = 64;

/// Tracking settings (the `[track]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackConfig {
    /// A tip detection further than this from a track's prediction starts a new track (mm).
    pub tip_gate_mm: f32,
    /// A palm further than this from a hand's prediction is a new hand (mm).
    pub hand_gate_mm: f32,
    /// Frames a tip track is updated blind before it is removed.
    pub tip_max_misses: u32,
    /// Frames a hand survives unseen (short occlusions).
    pub hand_max_misses: u32,
    /// Report a tip track while it has been blind for at most this many frames.
    pub report_blind_frames: u32,
    /// Report a tip track only once it has been measured in this many frames (1 = at once):
    /// extrema that flicker for a frame (a knuckle, a noise spur) are not reported...
    pub confirm_frames: u32,
    /// ...unless it stands this far beyond the fist sphere (its `strength`): a clearly
    /// extended finger is reported at once.
    pub confirm_strength: f32,
    /// Report the Kalman-filtered tip positions (true) or the measurements (false).
    pub report_filtered: bool,
    /// Acceleration noise of the tip filters (mm/s²).
    pub tip_accel_mm_s2: f32,
    /// Measurement noise of a detected tip (mm).
    pub tip_measure_mm: f32,
    pub palm_accel_mm_s2: f32,
    pub palm_measure_mm: f32,
    pub smoothing: OneEuroConfig,
}

impl Default for TrackConfig {
    fn default() -> Self {
        TrackConfig {
            tip_gate_mm: 40.0,
            hand_gate_mm: 180.0,
            tip_max_misses: 3,
            hand_max_misses: 10,
            report_blind_frames: 0,
            confirm_frames: 2,
            confirm_strength: 1.3,
            report_filtered: true,
            tip_accel_mm_s2: 40_000.0,
            tip_measure_mm: 2.0,
            palm_accel_mm_s2: 30_000.0,
            palm_measure_mm: 4.0,
            smoothing: OneEuroConfig::default(),
        }
    }
}

impl TrackConfig {
    /// Check every value; the error names the first bad key and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(&[
            ("track.tip_gate_mm", self.tip_gate_mm),
            ("track.hand_gate_mm", self.hand_gate_mm),
            ("track.tip_accel_mm_s2", self.tip_accel_mm_s2),
            ("track.tip_measure_mm", self.tip_measure_mm),
            ("track.palm_accel_mm_s2", self.palm_accel_mm_s2),
            ("track.palm_measure_mm", self.palm_measure_mm),
        ])?;
        let s = self.smoothing;
        if s.enabled {
            positive(&[("track.smoothing.min_cutoff_hz", s.min_cutoff_hz), ("track.smoothing.d_cutoff_hz", s.d_cutoff_hz)])?;
        }
        Ok(())
    }
}

/// A tracked fingertip as reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackedTip {
    pub id: u32,
    pub pos_mm: [f32; 3],
    pub px: [f32; 2],
    /// Frames since it was last measured (0 = measured in this frame).
    pub blind: u32,
}

/// A tracked hand as reported.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackedHand {
    pub id: u32,
    pub palm_mm: [f32; 3],
    /// The palm's velocity from its Kalman filter (mm/s, camera frame).
    pub palm_vel_mm_s: [f32; 3],
    pub palm_px: [f32; 2],
    /// The hand's facts as last observed: palm width, reach, fingers off the image, closed,
    /// partial.
    pub facts: HandFacts,
    pub tips: Vec<TrackedTip>,
    /// The fitted skeleton, when a stage estimated one.
    pub joints: Option<Joints>,
    pub letter: Option<Letter>,
    /// The user the hand belongs to (see [`users`]).
    pub user: u32,
    /// The user's own side, when the user shows both hands.
    pub side: Option<touchless_gestures::Side>,
}

/// The tracker's output for one frame. Entries beyond `len` are kept for reuse.
#[derive(Debug, Clone, Default)]
pub struct TrackedFrame {
    hands: Vec<TrackedHand>,
    len: usize,
}

impl TrackedFrame {
    pub fn hands(&self) -> &[TrackedHand] {
        &self.hands[..self.len]
    }
    /// Replace the hands (for tests and for sources that deliver tracked hands).
    pub fn set_for_test(&mut self, hands: Vec<TrackedHand>) {
        self.len = hands.len();
        self.hands = hands;
    }
    pub fn hands_mut(&mut self) -> &mut [TrackedHand] {
        &mut self.hands[..self.len]
    }
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }
    pub(crate) fn push(&mut self) -> &mut TrackedHand {
        if self.len == self.hands.len() {
            self.hands.push(TrackedHand { tips: Vec::with_capacity(MAX_TIP_TRACKS), ..Default::default() });
        }
        self.len += 1;
        let h = &mut self.hands[self.len - 1];
        h.tips.clear();
        h
    }
}

/// Association and smoothing back to back.
pub struct Tracker {
    pub hands: HandTracker,
    pub tips: TipTracker,
}

impl Tracker {
    pub fn new(config: TrackConfig) -> Self {
        Tracker { hands: HandTracker::new(config), tips: TipTracker::new(config) }
    }

    /// Forget every track (a new sequence); ids keep counting up.
    pub fn reset(&mut self) {
        self.hands.reset();
        self.tips.reset();
    }

    /// Advance to `t_ms` with this frame's estimates; writes the tracked hands.
    pub fn update<H: AsRef<HandEstimate>>(&mut self, t_ms: f64, obs: &[H], k: &Intrinsics, out: &mut TrackedFrame) {
        self.hands.update(t_ms, obs, k, out);
        self.tips.update(self.hands.dt(), self.hands.live(), obs, k, out);
    }

    /// Filters reset because their state stopped being finite.
    pub fn resets(&self) -> u64 {
        self.hands.resets + self.tips.resets
    }
}

pub(crate) fn d2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Tip;

    fn immediate() -> TrackConfig {
        TrackConfig { confirm_frames: 1, ..Default::default() }
    }

    fn obs(palm: [f32; 3], tips: &[[f32; 3]]) -> HandEstimate {
        HandEstimate {
            palm_mm: palm,
            facts: HandFacts { palm_radius_mm: 35.0, ..Default::default() },
            tips: tips.iter().map(|&p| Tip { pos_mm: p, px: [0.0, 0.0], strength: 1.0, finger: None }).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn ids_stay_stable_through_fast_motion_and_short_misses() {
        let k = Intrinsics::TOF_320X240;
        let mut tr = Tracker::new(immediate());
        let mut out = TrackedFrame::default();
        let mut ids = Vec::new();
        for i in 0..40 {
            let x = if i < 20 { 0.0 } else { (i - 20) as f32 * 60.0 }; // then 1.8 m/s
            let tips = [[x - 30.0, -90.0, 400.0], [x, -100.0, 400.0], [x + 30.0, -90.0, 400.0]];
            let o = if i == 25 { vec![] } else { vec![obs([x, 0.0, 420.0], &tips)] };
            tr.update(i as f64 * 33.3, &o, &k, &mut out);
            if i != 25 {
                assert_eq!(out.hands().len(), 1, "frame {i}");
                let h = &out.hands()[0];
                assert_eq!(h.id, 0);
                ids.push(h.tips.iter().map(|t| t.id).collect::<Vec<_>>());
            }
        }
        assert!(ids.iter().all(|v| v == &vec![0, 1, 2]), "tip ids changed: {ids:?}");
        // The palm filter has learnt the 1.8 m/s motion.
        let vx = out.hands()[0].palm_vel_mm_s[0];
        assert!((vx - 1800.0).abs() < 300.0, "palm velocity {vx} mm/s");
    }

    #[test]
    fn a_lost_tip_is_dropped_and_a_new_one_gets_a_new_id() {
        let k = Intrinsics::TOF_320X240;
        let mut tr = Tracker::new(immediate());
        let mut out = TrackedFrame::default();
        tr.update(0.0, &[obs([0.0, 0.0, 400.0], &[[0.0, -90.0, 400.0]])], &k, &mut out);
        for i in 1..6 {
            tr.update(i as f64 * 33.3, &[obs([0.0, 0.0, 400.0], &[])], &k, &mut out);
            assert!(out.hands()[0].tips.is_empty(), "blind tips are not reported by default");
        }
        tr.update(200.0, &[obs([0.0, 0.0, 400.0], &[[0.0, -90.0, 400.0]])], &k, &mut out);
        assert_eq!(out.hands()[0].tips[0].id, 1);
    }

    #[test]
    fn a_tip_seen_in_one_frame_only_is_not_reported_by_default() {
        let k = Intrinsics::TOF_320X240;
        let mut tr = Tracker::new(TrackConfig::default());
        let mut out = TrackedFrame::default();
        let steady = [0.0, -90.0, 400.0];
        tr.update(0.0, &[obs([0.0, 0.0, 400.0], &[steady])], &k, &mut out);
        assert!(out.hands()[0].tips.is_empty(), "not yet confirmed");
        tr.update(33.3, &[obs([0.0, 0.0, 400.0], &[steady, [60.0, 10.0, 390.0]])], &k, &mut out);
        let ids: Vec<u32> = out.hands()[0].tips.iter().map(|t| t.id).collect();
        assert_eq!(ids, vec![0], "the steady tip is reported, the one-frame flicker is not");
        tr.update(66.6, &[obs([0.0, 0.0, 400.0], &[steady])], &k, &mut out);
        assert_eq!(out.hands()[0].tips.len(), 1);
    }

    #[test]
    fn two_hands_keep_their_ids_when_they_cross_in_depth() {
        let k = Intrinsics::TOF_320X240;
        let mut tr = Tracker::new(immediate());
        let mut out = TrackedFrame::default();
        for i in 0..30 {
            let z = 400.0 + i as f32 * 5.0;
            let o = vec![
                obs([-150.0, 0.0, z], &[[-150.0, -90.0, z]]),
                obs([150.0, 0.0, 550.0 - i as f32 * 5.0], &[[150.0, -90.0, 550.0], [170.0, -80.0, 550.0]]),
            ];
            tr.update(i as f64 * 33.3, &o, &k, &mut out);
            let hs = out.hands();
            assert_eq!(hs.len(), 2);
            assert!(hs[0].palm_mm[0] < 0.0 && hs[1].palm_mm[0] > 0.0 && hs[0].id == 0 && hs[1].id == 1);
        }
    }
}

//! Tracking (thesis §3.4.1): hands and fingertips across frames, with stable ids.
//!
//! Each hand has a palm filter and a bank of 3D constant-velocity Kalman filters, one per
//! fingertip. Each frame: hands are predicted and paired with the observed palms
//! ([`assign`], gated); a matched hand's tip filters are first shifted by the palm's
//! innovation (how far the palm moved beyond its prediction, so fast global motion does not
//! break the tips' association), then paired with the detected tips by least total squared
//! distance (all permutations for five or fewer, the Hungarian method beyond). Unmatched
//! detections start tracks; unmatched tracks are updated blind (predicted only) until
//! `tip_max_misses`, then removed; hands likewise survive short occlusions. A filter whose
//! state stops being finite is reset and counted. An optional One Euro filter smooths
//! the reported positions.
//!
//! Cost: O(hands · tips!) at most 120 permutations per hand. Scratch: `Tracker`; no
//! allocation after warm-up (hand and tip slots are pooled).

pub mod assign;
pub mod kalman;
pub mod one_euro;
pub mod users;

use serde::{Deserialize, Serialize};

use crate::depth::Intrinsics;
use crate::fingertips::HandObservation;
use assign::Assigner;
use kalman::{Kalman3, KalmanNoise};
use one_euro::{OneEuro3, OneEuroConfig};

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
    pub fn validate(&self) -> Result<(), String> {
        let v =
            [self.tip_gate_mm, self.hand_gate_mm, self.tip_accel_mm_s2, self.tip_measure_mm, self.palm_accel_mm_s2, self.palm_measure_mm];
        if v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err("track gates and noise levels must be positive numbers".into());
        }
        let s = self.smoothing;
        if s.enabled && ![s.min_cutoff_hz, s.d_cutoff_hz].iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err("track.smoothing cutoffs must be positive".into());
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
    pub palm_radius_mm: f32,
    /// How far the hand reaches from its palm centre (mm), as last observed.
    pub extent_mm: f32,
    /// Mean depth of the hand's surface (mm), as last observed (0 when not measured).
    pub depth_mm: f32,
    /// Extended fingers running off the image in this frame's observation (no tip seen).
    pub border_tips: u8,
    /// Where they leave the image (mm, camera frame): the first `border_tips`.
    pub border_mm: [[f32; 3]; 5],
    /// The last observation looked closed (`HandObservation::closed`).
    pub closed: bool,
    /// The last observation saw only fingers reaching in from the image border, the palm
    /// outside it (`HandObservation::partial`).
    pub partial: bool,
    pub tips: Vec<TrackedTip>,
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
    fn clear(&mut self) {
        self.len = 0;
    }
    fn push(&mut self) -> &mut TrackedHand {
        if self.len == self.hands.len() {
            self.hands.push(TrackedHand { tips: Vec::with_capacity(MAX_TIP_TRACKS), ..Default::default() });
        }
        self.len += 1;
        let h = &mut self.hands[self.len - 1];
        h.tips.clear();
        h
    }
}

#[derive(Debug, Clone)]
struct TipTrack {
    id: u32,
    hits: u32,
    kf: Kalman3,
    misses: u32,
    euro: OneEuro3,
    px: [f32; 2],
    measured: [f32; 3],
}

#[derive(Debug, Clone)]
struct HandTrack {
    id: u32,
    palm: Kalman3,
    misses: u32,
    radius_mm: f32,
    extent_mm: f32,
    depth_mm: f32,
    border_tips: u8,
    border_mm: [[f32; 3]; 5],
    closed: bool,
    partial: bool,
    palm_px: [f32; 2],
    /// The palm as last observed, and how far it moved at this frame's observation.
    palm_obs: [f32; 3],
    shift: [f32; 3],
    tips: Vec<TipTrack>,
    matched: bool,
    /// The observation matched this frame.
    obs: Option<usize>,
}

/// The tracking stage.
pub struct Tracker {
    pub config: TrackConfig,
    hands: Vec<HandTrack>,
    pool: Vec<Vec<TipTrack>>,
    next_hand: u32,
    next_tip: u32,
    last_t_ms: Option<f64>,
    assigner: Assigner,
    cost: Vec<f32>,
    pairs: Vec<Option<usize>>,
    taken: Vec<bool>,
    /// Filters reset because their state stopped being finite.
    pub resets: u64,
}

fn d2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

impl Tracker {
    pub fn new(config: TrackConfig) -> Self {
        Tracker {
            config,
            hands: Vec::with_capacity(MAX_HAND_TRACKS),
            pool: Vec::with_capacity(MAX_HAND_TRACKS),
            next_hand: 0,
            next_tip: 0,
            last_t_ms: None,
            assigner: Assigner::default(),
            cost: Vec::with_capacity(MAX_HAND_TRACKS * MAX_TIP_TRACKS),
            pairs: Vec::with_capacity(MAX_HAND_TRACKS.max(MAX_TIP_TRACKS)),
            taken: Vec::with_capacity(MAX_HAND_TRACKS.max(MAX_TIP_TRACKS)),
            resets: 0,
        }
    }

    /// Forget every track (a new sequence); ids keep counting up.
    pub fn reset(&mut self) {
        while let Some(mut h) = self.hands.pop() {
            h.tips.clear();
            self.pool.push(h.tips);
        }
        self.last_t_ms = None;
    }

    fn noise_tip(&self) -> KalmanNoise {
        KalmanNoise { accel_mm_s2: self.config.tip_accel_mm_s2, measure_mm: self.config.tip_measure_mm }
    }
    fn noise_palm(&self) -> KalmanNoise {
        KalmanNoise { accel_mm_s2: self.config.palm_accel_mm_s2, measure_mm: self.config.palm_measure_mm }
    }

    /// Advance to `t_ms` with this frame's observations; writes the tracked hands.
    pub fn update(&mut self, t_ms: f64, obs: &[HandObservation], k: &Intrinsics, out: &mut TrackedFrame) {
        out.clear();
        let dt = match self.last_t_ms {
            Some(p) if t_ms > p && (t_ms - p).is_finite() => ((t_ms - p) / 1000.0) as f32,
            _ => 1.0 / 30.0,
        };
        self.last_t_ms = Some(t_ms);
        let (np, nt) = (self.noise_palm(), self.noise_tip());
        for h in &mut self.hands {
            h.palm.predict(dt, &np);
            for t in &mut h.tips {
                t.kf.predict(dt, &nt);
            }
            h.matched = false;
            h.obs = None;
        }
        // Pair hands with observed palms.
        let (rows, cols) = (self.hands.len(), obs.len());
        self.cost.clear();
        let gate2 = self.config.hand_gate_mm.powi(2);
        for h in &self.hands {
            for o in obs {
                // The filter's prediction, or where the palm was last seen: a palm whose
                // centre flips between two places gives the filter a velocity it does not have.
                let c = d2(h.palm.pos(), o.palm_mm).min(d2(h.palm_obs, o.palm_mm));
                self.cost.push(if c <= gate2 { c } else { f32::INFINITY });
            }
        }
        self.assigner.solve(&self.cost, rows, cols, &mut self.pairs);
        self.taken.clear();
        self.taken.resize(cols, false);
        for r in 0..rows {
            if let Some(c) = self.pairs[r] {
                self.taken[c] = true;
                let o = &obs[c];
                let h = &mut self.hands[r];
                if !h.palm.update(o.palm_mm, &np) {
                    h.palm = Kalman3::new(o.palm_mm, &np);
                    self.resets += 1;
                }
                // The palm's observed displacement: the hand's rigid motion, used to carry
                // the tips' last measurements forward for association.
                h.shift = if h.misses == 0 {
                    [o.palm_mm[0] - h.palm_obs[0], o.palm_mm[1] - h.palm_obs[1], o.palm_mm[2] - h.palm_obs[2]]
                } else {
                    [0.0; 3]
                };
                h.palm_obs = o.palm_mm;
                h.misses = 0;
                h.matched = true;
                h.obs = Some(c);
                h.radius_mm = o.palm_radius_mm;
                h.extent_mm = o.extent_mm;
                h.depth_mm = o.depth_mm;
                h.border_tips = o.border_tips;
                h.border_mm = o.border_mm;
                h.closed = o.closed;
                h.partial = o.partial;
                h.palm_px = o.palm_px;
            }
        }
        // New hands.
        for c in 0..cols {
            if !self.taken[c] && self.hands.len() < MAX_HAND_TRACKS {
                let o = &obs[c];
                let mut tips = self.pool.pop().unwrap_or_else(|| Vec::with_capacity(MAX_TIP_TRACKS));
                tips.clear();
                self.hands.push(HandTrack {
                    id: self.next_hand,
                    palm: Kalman3::new(o.palm_mm, &np),
                    misses: 0,
                    radius_mm: o.palm_radius_mm,
                    extent_mm: o.extent_mm,
                    depth_mm: o.depth_mm,
                    border_tips: o.border_tips,
                    border_mm: o.border_mm,
                    closed: o.closed,
                    partial: o.partial,
                    palm_px: o.palm_px,
                    palm_obs: o.palm_mm,
                    shift: [0.0; 3],
                    tips,
                    matched: true,
                    obs: Some(c),
                });
                self.next_hand = self.next_hand.wrapping_add(1);
            }
        }
        // Tips of each matched hand.
        for r in 0..self.hands.len() {
            let Some(o) = self.hands[r].obs.and_then(|c| obs.get(c)) else { continue };
            self.update_tips(r, o, dt);
        }
        // Age unmatched hands; drop old ones.
        let mut i = 0;
        while i < self.hands.len() {
            let h = &mut self.hands[i];
            if !h.matched {
                h.misses += 1;
                for t in &mut h.tips {
                    t.misses += 1;
                }
            }
            if h.misses > self.config.hand_max_misses || !h.palm.is_finite() {
                let mut h = self.hands.swap_remove(i);
                h.tips.clear();
                self.pool.push(h.tips);
                continue;
            }
            i += 1;
        }
        // Report matched hands, in id order for stable output.
        self.hands.sort_unstable_by_key(|h| h.id);
        let euro = self.config.smoothing;
        let report_blind = self.config.report_blind_frames;
        let confirm = self.config.confirm_frames;
        let filtered = self.config.report_filtered;
        for h in &mut self.hands {
            if !h.matched {
                continue;
            }
            let oh = out.push();
            oh.id = h.id;
            oh.palm_mm = h.palm.pos();
            oh.palm_vel_mm_s = h.palm.vel();
            oh.palm_px = k.image_from_camera(oh.palm_mm).unwrap_or(h.palm_px);
            oh.palm_radius_mm = h.radius_mm;
            oh.extent_mm = h.extent_mm;
            oh.depth_mm = h.depth_mm;
            oh.border_tips = h.border_tips;
            oh.border_mm = h.border_mm;
            oh.closed = h.closed;
            oh.partial = h.partial;
            for t in &mut h.tips {
                if t.misses > report_blind || t.hits < confirm {
                    continue;
                }
                let mut p = if filtered || t.misses > 0 { t.kf.pos() } else { t.measured };
                if euro.enabled {
                    p = t.euro.filter(p, dt, &euro);
                }
                let px = k.image_from_camera(p).unwrap_or(t.px);
                oh.tips.push(TrackedTip { id: t.id, pos_mm: p, px, blind: t.misses });
            }
            oh.tips.sort_unstable_by_key(|t| t.id);
        }
    }

    fn update_tips(&mut self, r: usize, o: &HandObservation, dt: f32) {
        let nt = self.noise_tip();
        let gate = self.config.tip_gate_mm;
        let h = &mut self.hands[r];
        let shift = h.shift;
        let (rows, cols) = (h.tips.len(), o.tips.len());
        self.cost.clear();
        for t in &h.tips {
            // Where the tip should be if the hand moved rigidly since it was last measured.
            let pred =
                if t.misses == 0 { [t.measured[0] + shift[0], t.measured[1] + shift[1], t.measured[2] + shift[2]] } else { t.kf.pos() };
            for d in &o.tips {
                // The palm's observed shift may be a glitch of the palm (its distance-transform
                // maximum moving between the palm and curled fingers) rather than motion:
                // the tip still where it was measured is the other hypothesis.
                let c = if t.misses == 0 { d2(pred, d.pos_mm).min(d2(t.measured, d.pos_mm)) } else { d2(pred, d.pos_mm) };
                self.cost.push(if c <= gate * gate { c } else { f32::INFINITY });
            }
        }
        self.assigner.solve(&self.cost, rows, cols, &mut self.pairs);
        self.taken.clear();
        self.taken.resize(cols, false);
        let palm_v = [shift[0] / dt, shift[1] / dt, shift[2] / dt];
        for ti in 0..rows {
            let t = &mut h.tips[ti];
            match self.pairs[ti] {
                Some(c) => {
                    self.taken[c] = true;
                    let d = o.tips[c];
                    // A manoeuvre the constant-velocity model cannot follow: restart the
                    // filter at the measurement, moving with the palm.
                    let jump = d2(t.kf.pos(), d.pos_mm) > gate * gate;
                    if jump || !t.kf.update(d.pos_mm, &nt) {
                        t.kf = Kalman3::new(d.pos_mm, &nt);
                        for a in 0..3 {
                            t.kf.x[a + 3] = palm_v[a];
                        }
                        if !jump {
                            self.resets += 1;
                        }
                    }
                    t.misses = 0;
                    t.hits = t.hits.saturating_add(1);
                    t.px = d.px;
                    t.measured = d.pos_mm;
                }
                None => t.misses += 1,
            }
        }
        for c in 0..cols {
            if !self.taken[c] && h.tips.len() < MAX_TIP_TRACKS {
                let d = o.tips[c];
                h.tips.push(TipTrack {
                    id: self.next_tip,
                    hits: if d.strength >= self.config.confirm_strength { self.config.confirm_frames } else { 1 },
                    kf: Kalman3::new(d.pos_mm, &nt),
                    misses: 0,
                    euro: OneEuro3::default(),
                    px: d.px,
                    measured: d.pos_mm,
                });
                self.next_tip = self.next_tip.wrapping_add(1);
            }
        }
        let max = self.config.tip_max_misses;
        h.tips.retain(|t| t.misses <= max && t.kf.is_finite());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fingertips::Tip;

    fn immediate() -> TrackConfig {
        TrackConfig { confirm_frames: 1, ..Default::default() }
    }

    fn obs(palm: [f32; 3], tips: &[[f32; 3]]) -> HandObservation {
        HandObservation {
            palm_mm: palm,
            palm_radius_mm: 35.0,
            tips: tips.iter().map(|&p| Tip { pos_mm: p, px: [0.0, 0.0], strength: 1.0 }).collect(),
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

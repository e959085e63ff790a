//! Hand association: which hand each estimate is, frame after frame. Each hand has a 3D
//! constant-velocity Kalman filter on its palm; each frame the filters are predicted and
//! paired with the observed palms by least total squared distance within
//! `TrackConfig::hand_gate_mm` ([`super::assign`]). An unpaired palm starts a hand; an unpaired
//! hand survives `hand_max_misses` frames unseen (short occlusions).
//!
//! Writes the reported hands (matched ones, in id order, tips not yet filled) and keeps the
//! list of hands this frame saw, [`LiveHand`], for the tip stage ([`super::tips`]).

use super::assign::Assigner;
use super::kalman::{Kalman3, KalmanNoise};
use super::{d2, TrackConfig, TrackedFrame, MAX_HAND_TRACKS};
use crate::depth::Intrinsics;
use crate::estimate::{HandEstimate, HandFacts, Letter};

/// A hand the association held this frame, in id order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveHand {
    pub id: u32,
    /// The estimate it was paired with this frame.
    pub obs: Option<usize>,
    /// How far its observed palm moved since the frame before (mm; 0 after a miss): the
    /// hand's rigid motion, which carries its tips' last measurements forward.
    pub shift: [f32; 3],
    /// False for a hand dropped at the end of this frame (its tips go with it).
    pub kept: bool,
}

#[derive(Debug, Clone)]
struct HandTrack {
    id: u32,
    palm: Kalman3,
    misses: u32,
    facts: HandFacts,
    /// The letter the hand showed at its last observation, as its estimate voted it.
    letter: Option<Letter>,
    palm_px: [f32; 2],
    /// The palm as last observed, and how far it moved at this frame's observation.
    palm_obs: [f32; 3],
    shift: [f32; 3],
    /// The estimate matched this frame.
    obs: Option<usize>,
}

/// The association stage.
pub struct HandTracker {
    pub config: TrackConfig,
    hands: Vec<HandTrack>,
    live: Vec<LiveHand>,
    next_hand: u32,
    last_t_ms: Option<f64>,
    dt: f32,
    assigner: Assigner,
    cost: Vec<f32>,
    pairs: Vec<Option<usize>>,
    taken: Vec<bool>,
    /// Palm filters reset because their state stopped being finite.
    pub resets: u64,
}

impl HandTracker {
    pub fn new(config: TrackConfig) -> Self {
        HandTracker {
            config,
            hands: Vec::with_capacity(MAX_HAND_TRACKS),
            live: Vec::with_capacity(MAX_HAND_TRACKS),
            next_hand: 0,
            last_t_ms: None,
            dt: 1.0 / 30.0,
            assigner: Assigner::default(),
            cost: Vec::with_capacity(MAX_HAND_TRACKS * MAX_HAND_TRACKS),
            pairs: Vec::with_capacity(MAX_HAND_TRACKS),
            taken: Vec::with_capacity(MAX_HAND_TRACKS),
            resets: 0,
        }
    }

    /// Forget every hand (a new sequence); ids keep counting up.
    pub fn reset(&mut self) {
        self.hands.clear();
        self.live.clear();
        self.last_t_ms = None;
    }

    /// The time step of the last update (s).
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// The hands of the last update, in id order.
    pub fn live(&self) -> &[LiveHand] {
        &self.live
    }

    fn noise(&self) -> KalmanNoise {
        KalmanNoise { accel_mm_s2: self.config.palm_accel_mm_s2, measure_mm: self.config.palm_measure_mm }
    }

    /// Advance to `t_ms` with this frame's estimates; writes the matched hands to `out`.
    pub fn update<H: AsRef<HandEstimate>>(&mut self, t_ms: f64, obs: &[H], k: &Intrinsics, out: &mut TrackedFrame) {
        out.clear();
        self.dt = match self.last_t_ms {
            Some(p) if t_ms > p && (t_ms - p).is_finite() => ((t_ms - p) / 1000.0) as f32,
            _ => 1.0 / 30.0,
        };
        self.last_t_ms = Some(t_ms);
        let np = self.noise();
        for h in &mut self.hands {
            h.palm.predict(self.dt, &np);
            h.obs = None;
        }
        self.pair(obs);
        self.start_new(obs);
        self.age();
        self.report(k, out);
    }

    /// Pair hands with observed palms and update the matched ones.
    fn pair<H: AsRef<HandEstimate>>(&mut self, obs: &[H]) {
        let np = self.noise();
        let (rows, cols) = (self.hands.len(), obs.len());
        self.cost.clear();
        let gate2 = self.config.hand_gate_mm.powi(2);
        for h in &self.hands {
            for o in obs {
                // The filter's prediction, or where the palm was last seen: a palm whose
                // centre flips between two places gives the filter a velocity it does not have.
                let p = o.as_ref().palm_mm;
                let c = d2(h.palm.pos(), p).min(d2(h.palm_obs, p));
                self.cost.push(if c <= gate2 { c } else { f32::INFINITY });
            }
        }
        self.assigner.solve(&self.cost, rows, cols, &mut self.pairs);
        self.taken.clear();
        self.taken.resize(cols, false);
        for r in 0..rows {
            let Some(c) = self.pairs[r] else { continue };
            self.taken[c] = true;
            let o = obs[c].as_ref();
            let h = &mut self.hands[r];
            if !h.palm.update(o.palm_mm, &np) {
                h.palm = Kalman3::new(o.palm_mm, &np);
                self.resets += 1;
            }
            h.shift = if h.misses == 0 {
                [o.palm_mm[0] - h.palm_obs[0], o.palm_mm[1] - h.palm_obs[1], o.palm_mm[2] - h.palm_obs[2]]
            } else {
                [0.0; 3]
            };
            h.palm_obs = o.palm_mm;
            h.misses = 0;
            h.obs = Some(c);
            h.facts = o.facts;
            h.letter = o.letter;
            h.palm_px = o.palm_px;
        }
    }

    /// A hand for every palm no hand took.
    fn start_new<H: AsRef<HandEstimate>>(&mut self, obs: &[H]) {
        let np = self.noise();
        for c in 0..obs.len() {
            if self.taken[c] || self.hands.len() >= MAX_HAND_TRACKS {
                continue;
            }
            let o = obs[c].as_ref();
            self.hands.push(HandTrack {
                id: self.next_hand,
                palm: Kalman3::new(o.palm_mm, &np),
                misses: 0,
                facts: o.facts,
                letter: o.letter,
                palm_px: o.palm_px,
                palm_obs: o.palm_mm,
                shift: [0.0; 3],
                obs: Some(c),
            });
            self.next_hand = self.next_hand.wrapping_add(1);
        }
    }

    /// Age the unmatched hands, list this frame's hands for the tip stage in id order, and
    /// drop the hands unseen too long (or whose filter failed).
    fn age(&mut self) {
        self.live.clear();
        for h in &mut self.hands {
            if h.obs.is_none() {
                h.misses += 1;
            }
        }
        self.hands.sort_unstable_by_key(|h| h.id);
        let max = self.config.hand_max_misses;
        for h in &self.hands {
            let kept = h.misses <= max && h.palm.is_finite();
            self.live.push(LiveHand { id: h.id, obs: h.obs, shift: h.shift, kept });
        }
        self.hands.retain(|h| h.misses <= max && h.palm.is_finite());
    }

    /// The matched hands, in id order, without their tips.
    fn report(&self, k: &Intrinsics, out: &mut TrackedFrame) {
        for h in self.hands.iter().filter(|h| h.obs.is_some()) {
            let oh = out.push();
            oh.id = h.id;
            oh.palm_mm = h.palm.pos();
            oh.palm_vel_mm_s = h.palm.vel();
            oh.palm_px = k.image_from_camera(oh.palm_mm).unwrap_or(h.palm_px);
            oh.facts = h.facts;
            oh.joints = None;
            oh.letter = h.letter;
        }
    }
}

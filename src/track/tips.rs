//! Fingertip smoothing: each hand's bank of 3D constant-velocity Kalman filters, one per
//! fingertip. A matched hand's tip filters are first carried by the palm's observed shift
//! (so fast global motion does not break the tips' association), then paired with the
//! detected tips by least total squared distance within `TrackConfig::tip_gate_mm` (all
//! permutations for five or fewer, the Hungarian method beyond). Tips are reported once
//! confirmed (`confirm_frames`, or at once when they stand out, `confirm_strength`), through
//! an optional One Euro filter.

use super::assign::Assigner;
use super::hands::LiveHand;
use super::kalman::{Kalman3, KalmanNoise};
use super::one_euro::OneEuro3;
use super::{d2, TrackConfig, TrackedFrame, TrackedTip, MAX_HAND_TRACKS, MAX_TIP_TRACKS};
use crate::depth::Intrinsics;
use crate::estimate::HandEstimate;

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

/// One hand's tip tracks.
#[derive(Debug, Clone)]
struct Bank {
    hand: u32,
    tips: Vec<TipTrack>,
}

/// The smoothing stage.
pub struct TipTracker {
    pub config: TrackConfig,
    /// One bank per hand of the association's last [`LiveHand`] list, in its order.
    banks: Vec<Bank>,
    pool: Vec<Vec<TipTrack>>,
    next_tip: u32,
    assigner: Assigner,
    cost: Vec<f32>,
    pairs: Vec<Option<usize>>,
    taken: Vec<bool>,
    /// Tip filters reset because their state stopped being finite.
    pub resets: u64,
}

impl TipTracker {
    pub fn new(config: TrackConfig) -> Self {
        TipTracker {
            config,
            banks: Vec::with_capacity(MAX_HAND_TRACKS),
            pool: Vec::with_capacity(MAX_HAND_TRACKS),
            next_tip: 0,
            assigner: Assigner::default(),
            cost: Vec::with_capacity(MAX_TIP_TRACKS * MAX_TIP_TRACKS),
            pairs: Vec::with_capacity(MAX_TIP_TRACKS),
            taken: Vec::with_capacity(MAX_TIP_TRACKS),
            resets: 0,
        }
    }

    /// Forget every tip track; ids keep counting up.
    pub fn reset(&mut self) {
        while let Some(mut b) = self.banks.pop() {
            b.tips.clear();
            self.pool.push(b.tips);
        }
    }

    fn noise(&self) -> KalmanNoise {
        KalmanNoise { accel_mm_s2: self.config.tip_accel_mm_s2, measure_mm: self.config.tip_measure_mm }
    }

    /// Advance the tip tracks by `dt` (s) for the association's `live` hands and this frame's
    /// estimates, and fill the tips of the hands in `out`.
    pub fn update<H: AsRef<HandEstimate>>(&mut self, dt: f32, live: &[LiveHand], obs: &[H], k: &Intrinsics, out: &mut TrackedFrame) {
        let nt = self.noise();
        for b in &mut self.banks {
            for t in &mut b.tips {
                t.kf.predict(dt, &nt);
            }
        }
        self.align(live);
        for (i, h) in live.iter().enumerate() {
            match h.obs.and_then(|c| obs.get(c)) {
                Some(o) => self.update_bank(i, o.as_ref(), h.shift, dt),
                None => self.banks[i].tips.iter_mut().for_each(|t| t.misses += 1),
            }
        }
        self.report(dt, k, out);
        self.drop_gone(live);
    }

    /// Order the banks as `live`, a new bank for each new hand.
    fn align(&mut self, live: &[LiveHand]) {
        for (i, h) in live.iter().enumerate() {
            match self.banks[i..].iter().position(|b| b.hand == h.id) {
                Some(j) => self.banks.swap(i, i + j),
                None => {
                    let mut tips = self.pool.pop().unwrap_or_else(|| Vec::with_capacity(MAX_TIP_TRACKS));
                    tips.clear();
                    self.banks.push(Bank { hand: h.id, tips });
                    let last = self.banks.len() - 1;
                    self.banks.swap(i, last);
                }
            }
        }
        while self.banks.len() > live.len() {
            if let Some(mut b) = self.banks.pop() {
                b.tips.clear();
                self.pool.push(b.tips);
            }
        }
    }

    /// Drop the banks of hands the association dropped.
    fn drop_gone(&mut self, live: &[LiveHand]) {
        for i in (0..live.len()).rev() {
            if !live[i].kept {
                let mut b = self.banks.remove(i);
                b.tips.clear();
                self.pool.push(b.tips);
            }
        }
    }

    /// Pair bank `i`'s tracks with the estimate's tips; start tracks for the rest.
    fn update_bank(&mut self, i: usize, o: &HandEstimate, shift: [f32; 3], dt: f32) {
        let nt = self.noise();
        let gate = self.config.tip_gate_mm;
        let tips = &mut self.banks[i].tips;
        let (rows, cols) = (tips.len(), o.tips.len());
        self.cost.clear();
        for t in tips.iter() {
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
            let t = &mut tips[ti];
            let Some(c) = self.pairs[ti] else {
                t.misses += 1;
                continue;
            };
            self.taken[c] = true;
            let d = o.tips[c];
            // A manoeuvre the constant-velocity model cannot follow: restart the filter at
            // the measurement, moving with the palm.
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
        for c in 0..cols {
            if !self.taken[c] && tips.len() < MAX_TIP_TRACKS {
                let d = o.tips[c];
                tips.push(TipTrack {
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
        tips.retain(|t| t.misses <= max && t.kf.is_finite());
    }

    /// The confirmed tips of each reported hand, in id order.
    fn report(&mut self, dt: f32, k: &Intrinsics, out: &mut TrackedFrame) {
        let euro = self.config.smoothing;
        let report_blind = self.config.report_blind_frames;
        let confirm = self.config.confirm_frames;
        let filtered = self.config.report_filtered;
        for oh in out.hands_mut() {
            let Some(b) = self.banks.iter_mut().find(|b| b.hand == oh.id) else { continue };
            for t in &mut b.tips {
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
}

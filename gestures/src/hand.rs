//! Per-hand state: a short history of the palm, the steadied finger count, the cursor pose
//! and the hand's accumulated roll in the image plane. Fixed-size; nothing grows.

use crate::config::GestureConfig;
use crate::input::{Finger, HandInput, TipInput};

/// Samples kept per hand: ~2.8 s at 90 fps, enough for every recogniser's window.
pub(crate) const HISTORY: usize = 256;
/// Tips remembered from the previous frame (for the roll).
const PREV_TIPS: usize = 8;
/// The track id standing for an extended finger out of view (no tracker gives it); with two
/// out of view, for the higher one in the image (the index of a cursor pose).
pub const UNSEEN_TIP: u32 = u32::MAX;
/// With two extended fingers out of view, the lower one (the thumb of a cursor pose).
const UNSEEN_LOWER: u32 = u32::MAX - 1;

/// The highest (least image y) of the points where fingers leave the image.
fn highest_unseen(h: &HandInput) -> Option<[f32; 3]> {
    h.unseen_mm.iter().copied().min_by(|a, b| a[1].total_cmp(&b[1]))
}

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Sample {
    pub t_ms: f64,
    pub palm: [f32; 3],
    /// Mean depth of the hand's surface (mm), NaN when the input does not give it.
    pub depth: f32,
    /// The steadied finger count.
    pub count: u8,
    /// The count as reported.
    pub raw: u8,
    /// This frame looks closed: no tip, or one tip much nearer the palm than the open
    /// hand's tips were (a knuckle or the thumb on a fist, not an extended finger).
    pub fist: bool,
    /// The accumulated roll (degrees) and whether it was measured in this frame.
    pub roll: f32,
    pub roll_valid: bool,
    /// The tips' accumulated image-plane motion (x, y mm): each frame adds the mean step of
    /// the tips seen in both frames (nothing with fewer than two). It follows the hand when
    /// the palm centre slides between palm and wrist.
    pub flow: [f32; 2],
}

/// The state a jump reset clears: the history's length and the grasp's open and closed
/// memory.
#[derive(Debug, Clone, Copy)]
struct Cleared {
    len: usize,
    last_open_ms: f64,
    was_closed: bool,
    last_weak_open_ms: f64,
    was_weak_closed: bool,
}

/// Continuous single-hand gestures in progress.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Active {
    pub id: u32,
    pub since_ms: f64,
    /// Rotate: the roll at the start; cursor: unused.
    pub anchor: f32,
    /// Cursor: the index tip's track id.
    pub tip: u32,
    pub letter: char,
}

#[derive(Debug, Clone)]
pub(crate) struct HandState {
    pub id: u32,
    pub user: u32,
    pub seen: bool,
    pub last_seen_ms: f64,
    ring: [Sample; HISTORY],
    head: usize,
    len: usize,
    /// What the last jump reset cleared, kept for one frame: a palm back where it was before
    /// the jump was a one-frame glitch (the palm centre landing on the forearm), not another
    /// hand, and gets its history back.
    undo: Option<Cleared>,
    // Steadied finger count.
    pub count: u8,
    pending: u8,
    pending_since: f64,
    /// The hand counted as closed (few fingers, on average) in the previous frame.
    pub was_closed: bool,
    /// The last time the hand was open (the grasp's open count held for `open_hold_ms`).
    pub last_open_ms: f64,
    /// The same for the weak open of `GraspConfig::weak_open_fingers`, and whether the hand
    /// was closed over `weak_closed_ms` in the previous frame.
    pub last_weak_open_ms: f64,
    pub was_weak_closed: bool,
    /// Mean distance of the open hand's tips from the palm (mm), 0 until seen open.
    pub reach_mm: f32,
    /// The open hand's extent (mm), when the input measures it.
    pub open_extent_mm: f32,
    // Cursor pose (thumb-and-index "L").
    pub l_shape: bool,
    pub pose_since: Option<f64>,
    /// The index's track id ([`UNSEEN_TIP`] while it is out of view) and position.
    pub index_tip: Option<(u32, [f32; 3])>,
    // Roll (degrees, positive counter-clockwise as the user sees it), accumulated from the
    // turning of the tips that persist between frames.
    pub roll_deg: f32,
    pub roll_valid: bool,
    pub roll_invalid_since: Option<f64>,
    pub roll_rate_deg_s: f32,
    prev_tips: [(u32, [f32; 3]); PREV_TIPS],
    prev_tips_len: usize,
    prev_t_ms: f64,
    pub roll_anchor: f32,
    /// The roll's path since the anchor was set (degrees, every turn counted positive).
    pub roll_path: f32,
    /// During a rotation: the roll furthest from its anchor in the rotation's direction.
    pub roll_extreme: f32,
    pub roll_rest_since: Option<f64>,
    // Recogniser state.
    pub last_swipe_ms: f64,
    pub last_swipe_dir: Option<crate::event::Direction>,
    pub rested_since_swipe: bool,
    pub slow_since: Option<f64>,
    pub last_push_ms: f64,
    pub last_grasp_ms: f64,
    pub rotate: Option<Active>,
    pub cursor: Option<Active>,
    pub letter: Option<Active>,
    pub letter_candidate: Option<(char, f64)>,
    pub letter_off_since: Option<f64>,
    /// In a two-handed gesture this frame (zoom or window): single-hand motions are not read.
    pub busy: bool,
}

impl HandState {
    pub fn new(h: &HandInput, t_ms: f64) -> Self {
        HandState {
            id: h.id,
            user: h.user,
            seen: true,
            last_seen_ms: t_ms,
            ring: [Sample::default(); HISTORY],
            head: 0,
            len: 0,
            undo: None,
            count: h.extended,
            pending: h.extended,
            pending_since: t_ms,
            was_closed: false,
            last_open_ms: f64::NEG_INFINITY,
            last_weak_open_ms: f64::NEG_INFINITY,
            was_weak_closed: false,
            reach_mm: 0.0,
            open_extent_mm: 0.0,
            l_shape: false,
            pose_since: None,
            index_tip: None,
            roll_deg: 0.0,
            roll_valid: false,
            roll_invalid_since: Some(t_ms),
            roll_rate_deg_s: 0.0,
            prev_tips: [(0, [0.0; 3]); PREV_TIPS],
            prev_tips_len: 0,
            prev_t_ms: t_ms,
            roll_anchor: 0.0,
            roll_extreme: 0.0,
            roll_path: 0.0,
            roll_rest_since: None,
            last_swipe_ms: f64::NEG_INFINITY,
            last_swipe_dir: None,
            rested_since_swipe: true,
            slow_since: None,
            last_push_ms: f64::NEG_INFINITY,
            last_grasp_ms: f64::NEG_INFINITY,
            rotate: None,
            cursor: None,
            letter: None,
            letter_candidate: None,
            letter_off_since: None,
            busy: false,
        }
    }

    /// The newest sample.
    pub fn now(&self) -> Sample {
        self.ring[(self.head + HISTORY - 1) % HISTORY]
    }

    /// The oldest sample no older than `window_ms` before the newest one.
    pub fn back(&self, window_ms: f64) -> Sample {
        let now = self.now();
        let mut best = now;
        for k in 1..self.len {
            let s = self.ring[(self.head + HISTORY - 1 - k) % HISTORY];
            if now.t_ms - s.t_ms > window_ms {
                break;
            }
            best = s;
        }
        best
    }

    /// The newest sample older than `window_ms` before the newest one that showed a finger,
    /// if the history holds one.
    pub fn last_shown_before(&self, window_ms: f64) -> Option<Sample> {
        let now = self.now();
        (1..self.len).map(|k| self.ring[(self.head + HISTORY - 1 - k) % HISTORY]).find(|s| now.t_ms - s.t_ms > window_ms && s.raw > 0)
    }

    /// Consecutive samples (newer, older) within `window_ms` of the newest, newest first.
    fn pairs(&self, window_ms: f64) -> impl Iterator<Item = (Sample, Sample)> + '_ {
        let now = self.now();
        (1..self.len)
            .map(move |k| (self.ring[(self.head + HISTORY - k) % HISTORY], self.ring[(self.head + HISTORY - 1 - k) % HISTORY]))
            .take_while(move |(_, b)| now.t_ms - b.t_ms <= window_ms)
    }

    /// The palm's frame-to-frame steps along `axis` (mm, unsigned) over the samples within
    /// `window_ms`, newest first.
    fn steps(&self, window_ms: f64, axis: usize) -> impl Iterator<Item = f32> + '_ {
        self.pairs(window_ms).map(move |(a, b)| (a.palm[axis] - b.palm[axis]).abs())
    }

    /// The largest single-frame step of the palm along `axis` within `window_ms` (mm). A
    /// tracking glitch moves the palm in one step; a real motion in many.
    pub fn max_step(&self, window_ms: f64, axis: usize) -> f32 {
        self.steps(window_ms, axis).fold(0.0, f32::max)
    }

    /// The same for the tips' flow (`Sample::flow`, axis 0 or 1).
    pub fn max_flow_step(&self, window_ms: f64, axis: usize) -> f32 {
        self.pairs(window_ms).map(|(a, b)| (a.flow[axis] - b.flow[axis]).abs()).fold(0.0, f32::max)
    }

    /// The largest single-frame depth step of the palm within `window_ms` that the hand's
    /// surface depth did not follow (moving less than `follow` times as far the same way, or
    /// not measured) (mm). A palm centre that jumps onto curled fingers moves alone; a hand
    /// pushed fast moves its whole surface in the same frame.
    pub fn max_lone_step(&self, window_ms: f64, follow: f32) -> f32 {
        self.pairs(window_ms)
            .map(|(a, b)| {
                let (palm, surface) = (a.palm[2] - b.palm[2], a.depth - b.depth);
                let followed = surface.is_finite() && palm * surface > 0.0 && surface.abs() >= follow * palm.abs();
                if followed {
                    0.0
                } else {
                    palm.abs()
                }
            })
            .fold(0.0, f32::max)
    }

    /// The largest and the sum of the hand's surface depth steps within `window_ms` (mm;
    /// infinite if a sample has no surface depth).
    pub fn surface_motion(&self, window_ms: f64) -> (f32, f32) {
        self.pairs(window_ms)
            .map(|(a, b)| {
                let d = (a.depth - b.depth).abs();
                if d.is_finite() {
                    d
                } else {
                    f32::INFINITY
                }
            })
            .fold((0.0, 0.0), |(m, s), d| (m.max(d), s + d))
    }

    /// The palm's path length along `axis` within `window_ms` (the sum of its steps).
    pub fn path(&self, window_ms: f64, axis: usize) -> f32 {
        self.steps(window_ms, axis).sum()
    }

    /// Of the frames within `window_ms`: how many there are, and how many reported a finger
    /// count that `pred` accepts.
    pub fn raw_counts(&self, window_ms: f64, pred: impl Fn(u8) -> bool) -> (usize, usize) {
        let now = self.now();
        let (mut n, mut hits) = (0usize, 0usize);
        for k in 0..self.len {
            let s = self.ring[(self.head + HISTORY - 1 - k) % HISTORY];
            if now.t_ms - s.t_ms > window_ms {
                break;
            }
            n += 1;
            hits += pred(s.raw) as usize;
        }
        (n, hits)
    }

    /// Whether every frame within `window_ms` looks closed, and the number of frames.
    pub fn closed_over(&self, window_ms: f64) -> (bool, usize) {
        let now = self.now();
        let (mut all, mut n) = (true, 0usize);
        for k in 0..self.len {
            let s = self.ring[(self.head + HISTORY - 1 - k) % HISTORY];
            if now.t_ms - s.t_ms > window_ms {
                break;
            }
            all &= s.fist;
            n += 1;
        }
        (all, n)
    }

    /// Span of the history in ms.
    pub fn history_ms(&self) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let oldest = self.ring[(self.head + HISTORY - self.len) % HISTORY];
        self.now().t_ms - oldest.t_ms
    }

    pub fn update(&mut self, h: &HandInput, t_ms: f64, cfg: &GestureConfig) {
        self.forget_another_hand(h, cfg);
        self.seen = true;
        self.last_seen_ms = t_ms;
        self.user = h.user;
        // Steady the finger count.
        let raw = h.extended;
        if raw != self.pending {
            self.pending = raw;
            self.pending_since = t_ms;
        }
        if t_ms - self.pending_since >= cfg.pose.count_stable_ms || self.len == 0 {
            self.count = self.pending;
        }
        self.cursor_pose(h, t_ms, cfg);
        let (step, common) = self.roll(h, t_ms, cfg);
        let fist = self.fist(h, raw, cfg);
        self.record(h, t_ms, raw, fist, (step, common));
        self.open_state(t_ms, cfg);
    }

    /// A palm that jumps further than a hand moves in one frame is another hand under this
    /// id (a tracker swap): its history says nothing about this one, unless the palm is back
    /// the next frame.
    fn forget_another_hand(&mut self, h: &HandInput, cfg: &GestureConfig) {
        // Gestures in progress are kept (they end by their own rules); what motion and shape
        // changes are measured against starts afresh.
        let dist = |p: [f32; 3]| ((h.palm_mm[0] - p[0]).powi(2) + (h.palm_mm[1] - p[1]).powi(2) + (h.palm_mm[2] - p[2]).powi(2)).sqrt();
        // Back, one frame after a jump, to within a jump of where the palm was before it: the
        // jump was a glitch. Its sample goes (its slot held the oldest sample of a full ring),
        // the history before it comes back.
        if let Some(c) = self.undo.take() {
            let before = self.ring[(self.head + HISTORY - 2) % HISTORY].palm;
            if self.len == 1 && c.len > 0 && dist(before) <= cfg.pose.jump_reset_mm {
                self.head = (self.head + HISTORY - 1) % HISTORY;
                self.len = c.len.min(HISTORY - 1);
                self.last_open_ms = c.last_open_ms;
                self.was_closed = c.was_closed;
                self.last_weak_open_ms = c.last_weak_open_ms;
                self.was_weak_closed = c.was_weak_closed;
                // The glitch frame's tips (found about the wrong palm) measure no roll or flow.
                self.prev_tips_len = 0;
            }
        }
        if self.len > 0 {
            let d = dist(self.now().palm);
            // A fist the tracker still sees closed keeps its history: a fist pointed at the
            // sensor has no palm to centre on, and its centre moves between the fist and
            // the wrist from frame to frame.
            let fist_moved = h.closed == Some(true) && self.now().fist;
            if d > cfg.pose.jump_reset_mm && !fist_moved {
                self.undo = Some(Cleared {
                    len: self.len,
                    last_open_ms: self.last_open_ms,
                    was_closed: self.was_closed,
                    last_weak_open_ms: self.last_weak_open_ms,
                    was_weak_closed: self.was_weak_closed,
                });
                self.len = 0;
                self.last_open_ms = f64::NEG_INFINITY;
                self.was_closed = false;
                self.last_weak_open_ms = f64::NEG_INFINITY;
                self.was_weak_closed = false;
                self.prev_tips_len = 0;
            }
        }
    }

    /// The cursor pose and the index tip.
    fn cursor_pose(&mut self, h: &HandInput, t_ms: f64, cfg: &GestureConfig) {
        // The cursor pose: two fingers at a wide angle, or a known thumb and index. Judged
        // only when the two are the only extended fingers: the two tips, one tip and a finger
        // out of view (a hand near the sensor, its index held up off the image; where it
        // leaves the image stands in for its tip), or both out of view (a hand so near that
        // the index leaves the image at the top and the thumb at the side). Beside a third
        // finger out of view, a second tip is some other finger or a flicker, and the shape
        // judged before stands.
        let unseen = |id: u32, pos_mm: [f32; 3]| TipInput { id, pos_mm, finger: None };
        let pair = match (h.tips.len(), h.extended, h.unseen_mm.len()) {
            (2, 2, _) => Some((h.tips[0], h.tips[1])),
            (1, 2, 1) => Some((h.tips[0], unseen(UNSEEN_TIP, h.unseen_mm[0]))),
            (0, 2, 2) => {
                let (p, q) = (h.unseen_mm[0], h.unseen_mm[1]);
                let (hi, lo) = if p[1] <= q[1] { (p, q) } else { (q, p) };
                Some((unseen(UNSEEN_TIP, hi), unseen(UNSEEN_LOWER, lo)))
            }
            _ => None,
        };
        if let Some((a, b)) = pair {
            let known =
                matches!((a.finger, b.finger), (Some(Finger::Thumb), Some(Finger::Index)) | (Some(Finger::Index), Some(Finger::Thumb)));
            let unknown = a.finger.is_none() || b.finger.is_none();
            let va = [a.pos_mm[0] - h.palm_mm[0], a.pos_mm[1] - h.palm_mm[1]];
            let vb = [b.pos_mm[0] - h.palm_mm[0], b.pos_mm[1] - h.palm_mm[1]];
            let (na, nb) = ((va[0] * va[0] + va[1] * va[1]).sqrt(), (vb[0] * vb[0] + vb[1] * vb[1]).sqrt());
            let cos = if na > 1e-3 && nb > 1e-3 { (va[0] * vb[0] + va[1] * vb[1]) / (na * nb) } else { 1.0 };
            let wide = cos.clamp(-1.0, 1.0).acos().to_degrees() >= cfg.pose.cursor_min_angle_deg;
            let reach = na.min(nb) >= cfg.pose.cursor_min_reach_ratio * na.max(nb);
            self.l_shape = known || (unknown && wide && reach);
            // The index: named, else the higher one in the image (the thumb sits lower).
            let index = match (a.finger, b.finger) {
                (Some(Finger::Index), _) => a,
                (_, Some(Finger::Index)) => b,
                _ if a.pos_mm[1] <= b.pos_mm[1] => a,
                _ => b,
            };
            self.index_tip = Some((index.id, index.pos_mm));
        } else if let Some((id, _)) = self.index_tip {
            // Follow the index while it lives: its track, or while out of view, where it
            // leaves the image.
            self.index_tip = match id {
                UNSEEN_TIP => highest_unseen(h).map(|p| (id, p)),
                _ => h.tips.iter().find(|t| t.id == id).map(|t| (t.id, t.pos_mm)),
            };
        }
        let pose = self.count == 2 && self.l_shape;
        if pose {
            self.pose_since.get_or_insert(t_ms);
        } else {
            self.pose_since = None;
        }
    }

    /// Roll and flow from the tips seen in this frame and the last; returns the tips' summed
    /// step and how many tips it sums.
    fn roll(&mut self, h: &HandInput, t_ms: f64, cfg: &GestureConfig) -> ([f32; 2], u32) {
        // Roll: the mean turn, about the palm, of the tips seen in both frames; and their
        // mean step (the flow).
        let mut sum = 0.0f32;
        let mut n = 0;
        let (mut step, mut common) = ([0.0f32; 2], 0u32);
        for t in &h.tips {
            let Some(&(_, p)) = self.prev_tips[..self.prev_tips_len].iter().find(|(id, _)| *id == t.id) else { continue };
            step[0] += t.pos_mm[0] - p[0];
            step[1] += t.pos_mm[1] - p[1];
            common += 1;
            let (ax, ay) = (p[0] - self.now().palm[0], p[1] - self.now().palm[1]);
            let (bx, by) = (t.pos_mm[0] - h.palm_mm[0], t.pos_mm[1] - h.palm_mm[1]);
            if ax.hypot(ay) < 35.0 || bx.hypot(by) < 35.0 {
                continue;
            }
            let mut d = by.atan2(bx) - ay.atan2(ax);
            if d > std::f32::consts::PI {
                d -= 2.0 * std::f32::consts::PI;
            } else if d < -std::f32::consts::PI {
                d += 2.0 * std::f32::consts::PI;
            }
            sum += d;
            n += 1;
        }
        let valid = self.len > 0 && self.count >= cfg.rotate.min_fingers && n >= 2;
        let dt = ((t_ms - self.prev_t_ms) / 1000.0) as f32;
        if valid {
            let d = (sum / n as f32).to_degrees();
            self.roll_deg += d;
            self.roll_path += d.abs();
            // The rate over the last `rate_window_ms` of measured roll: frame-to-frame turns
            // of a far hand are mostly depth noise (a few degrees per frame, tens of degrees
            // per second), which would never let a rotation rest and end.
            let w = cfg.rotate.rate_window_ms;
            let then = self.back(w);
            let span = ((t_ms - then.t_ms) / 1000.0) as f32;
            let rate = if then.roll_valid && span > 0.5 * (w / 1000.0) as f32 {
                (self.roll_deg - then.roll) / span
            } else if dt > 1e-4 {
                d / dt
            } else {
                0.0
            };
            self.roll_rate_deg_s = rate;
            self.roll_invalid_since = None;
        } else {
            self.roll_rate_deg_s = 0.0;
            self.roll_invalid_since.get_or_insert(t_ms);
        }
        self.roll_valid = valid;
        self.prev_tips_len = 0;
        for t in h.tips.iter().take(PREV_TIPS) {
            self.prev_tips[self.prev_tips_len] = (t.id, t.pos_mm);
            self.prev_tips_len += 1;
        }
        self.prev_t_ms = t_ms;
        (step, common)
    }

    /// Whether the hand looks like a fist, measured against the open hand's reach.
    fn fist(&mut self, h: &HandInput, raw: u8, cfg: &GestureConfig) -> bool {
        // The open hand's reach: how far its tips lie from the palm.
        let dist = |p: [f32; 3]| ((p[0] - h.palm_mm[0]).powi(2) + (p[1] - h.palm_mm[1]).powi(2) + (p[2] - h.palm_mm[2]).powi(2)).sqrt();
        if raw >= 4 {
            let mean = h.tips.iter().map(|t| dist(t.pos_mm)).sum::<f32>() / h.tips.len().max(1) as f32;
            self.reach_mm = if self.reach_mm > 0.0 { 0.9 * self.reach_mm + 0.1 * mean } else { mean };
        }
        if let Some(e) = h.extent_mm.filter(|e| e.is_finite() && *e > 0.0) {
            if raw >= 4 {
                self.open_extent_mm = if self.open_extent_mm > 0.0 { 0.9 * self.open_extent_mm + 0.1 * e } else { e };
            }
        }
        // A hand whose tips were lost but which reaches as far as when it was open (the
        // tracker, not the hand, lost them) is no fist. One that reaches much further has
        // changed shape too: a fist whose forearm the tracker counted as hand.
        let shrunk = match h.extent_mm.filter(|e| e.is_finite()) {
            Some(e) if self.open_extent_mm > 0.0 => {
                let up = cfg.grasp.closed_extent_up;
                e < cfg.grasp.closed_extent * self.open_extent_mm || (up > 0.0 && e > up * self.open_extent_mm)
            }
            _ => true,
        };
        // Or the tracker saw a fist, with at most its front taken for a tip.
        (h.closed == Some(true) && h.tips.len() <= 1)
            || (shrunk
                && match h.tips.len() {
                    0 => true,
                    1 => self.reach_mm > 0.0 && dist(h.tips[0].pos_mm) < cfg.grasp.closed_reach * self.reach_mm,
                    _ => false,
                })
    }

    /// The frame's sample into the history ring.
    fn record(&mut self, h: &HandInput, t_ms: f64, raw: u8, fist: bool, (step, common): ([f32; 2], u32)) {
        // History.
        let mut flow = if self.len > 0 { self.now().flow } else { [0.0; 2] };
        if self.len > 0 && common >= 2 {
            flow[0] += step[0] / common as f32;
            flow[1] += step[1] / common as f32;
        }
        self.ring[self.head] = Sample {
            t_ms,
            palm: h.palm_mm,
            depth: h.depth_mm.unwrap_or(f32::NAN),
            count: self.count,
            raw,
            fist,
            roll: self.roll_deg,
            roll_valid: self.roll_valid,
            flow,
        };
        self.head = (self.head + 1) % HISTORY;
        self.len = (self.len + 1).min(HISTORY);
    }

    /// When the hand was last open (and weakly open).
    fn open_state(&mut self, t_ms: f64, cfg: &GestureConfig) {
        // Open: over `open_hold_ms` the reported count averages within half a finger of the
        // open count (an open hand's count flickers by one or two as tips come and go).
        let (mut sum, mut n, mut most) = (0u32, 0u32, 0u8);
        for k in 0..self.len {
            let s = self.ring[(self.head + HISTORY - 1 - k) % HISTORY];
            if t_ms - s.t_ms > cfg.grasp.open_hold_ms {
                break;
            }
            sum += s.raw as u32;
            n += 1;
            most = most.max(s.raw);
        }
        let span = self.history_ms();
        let held = n >= 3 && span >= cfg.grasp.open_hold_ms * 0.9;
        let mean = sum as f32 / n.max(1) as f32;
        if held && mean >= cfg.grasp.open_min_fingers as f32 - 0.5 {
            self.last_open_ms = t_ms;
        }
        // A far open hand, its count flickering between three and five.
        if held && cfg.grasp.weak_closed_ms > 0.0 && mean >= cfg.grasp.weak_open_fingers && most >= cfg.grasp.open_min_fingers {
            self.last_weak_open_ms = t_ms;
        }
    }

    /// Record a swipe by this hand (its cooldown and return-stroke block start now).
    pub fn swiped(&mut self, t_ms: f64, dir: crate::event::Direction) {
        self.last_swipe_ms = t_ms;
        self.last_swipe_dir = Some(dir);
        self.rested_since_swipe = false;
    }

    pub fn in_cursor_pose(&self) -> bool {
        self.pose_since.is_some()
    }
}

//! The gesture layer: tracked hands in, gesture events and touch points out (thesis section
//! 3.6.1). It knows nothing of depth images, of the tracker or of sockets: it reads its own
//! [`FrameInput`], so any hand tracker can feed it.
//!
//! ```
//! use touchless_gestures::{FrameInput, Gestures, GestureConfig, HandInput};
//! let mut g = Gestures::new(GestureConfig::default());
//! let (mut events, mut touches) = (Vec::new(), Vec::new());
//! let mut frame = FrameInput::default();
//! for i in 0..30 {
//!     frame.t_ms = i as f64 * 33.3;
//!     frame.hands.clear();
//!     // The palm sweeps 1.2 m/s towards +x: the user's left.
//!     let x = -150.0 + 40.0 * i as f32;
//!     frame.hands.push(HandInput { id: 1, palm_mm: [x, 0.0, 600.0], palm_vel_mm_s: [1200.0, 0.0, 0.0], extended: 5, ..Default::default() });
//!     g.process(&frame, &mut events, &mut touches);
//!     if events.iter().any(|e| e.kind == touchless_gestures::Kind::Swipe) { break; }
//! }
//! assert_eq!(events[0].direction, Some(touchless_gestures::Direction::Left));
//! ```
//!
//! Per frame: update each hand's state ([`hand`]), end the gestures of hands that are gone,
//! run the two-handed recognisers per user (zoom, window), then the single-hand ones
//! (swipe, push, grasp, rotate, cursor and select, letter), then the touches. Priorities: a
//! hand in a zoom or window makes no swipe, cursor or rotation; two hands moving apart make
//! no swipes; the return stroke after a swipe is not a swipe; every recogniser has a
//! cooldown. Cost: O(hands + tips) per frame. Allocates nothing once its tables have grown
//! to the largest number of hands and touches seen.

pub mod config;
pub mod event;
mod hand;
pub mod input;
mod pair;
mod single;
mod touch;

pub use config::GestureConfig;
pub use event::{Direction, GestureEvent, Hands, Kind, Phase, Rect, Shape, Touch, TouchPhase};
pub use input::{Finger, FrameInput, HandInput, LetterInput, Side, TipInput};

use hand::HandState;

/// Hands followed at once; further hands in a frame are ignored.
pub const MAX_HANDS: usize = 16;
/// Touch points followed at once.
pub const MAX_TOUCHES: usize = 64;

/// Two-handed gesture state of one user.
#[derive(Debug, Clone, Copy)]
pub(crate) struct UserState {
    pub user: u32,
    pub seen: bool,
    pub zoom: pair::PairState,
    pub window: pair::PairState,
}

/// The recogniser: feed it every frame, in time order.
#[derive(Debug, Clone)]
pub struct Gestures {
    pub config: GestureConfig,
    hands: Vec<HandState>,
    users: Vec<UserState>,
    touches: touch::Touches,
    next_id: u32,
    last_t_ms: f64,
}

impl Gestures {
    pub fn new(config: GestureConfig) -> Self {
        Gestures {
            config,
            hands: Vec::with_capacity(MAX_HANDS),
            users: Vec::with_capacity(MAX_HANDS),
            touches: touch::Touches::default(),
            next_id: 1,
            last_t_ms: f64::NEG_INFINITY,
        }
    }

    /// Forget every hand (ending nothing): for a new sequence.
    pub fn reset(&mut self) {
        self.hands.clear();
        self.users.clear();
        self.touches.clear();
        self.last_t_ms = f64::NEG_INFINITY;
    }

    fn new_id(&mut self) -> u32 {
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1).max(1);
        id
    }

    /// Process one frame: `events` and `touches` are cleared and filled with what happened
    /// in it. A frame older than the previous one, or with a non-finite time, is ignored.
    pub fn process(&mut self, frame: &FrameInput, events: &mut Vec<GestureEvent>, touches: &mut Vec<Touch>) {
        events.clear();
        touches.clear();
        let t = frame.t_ms;
        if !t.is_finite() || t < self.last_t_ms {
            return;
        }
        self.last_t_ms = t;
        for h in &mut self.hands {
            h.seen = false;
        }
        // Update or create the hand states.
        for h in frame.hands.iter().filter(|h| h.is_finite()) {
            match self.hands.iter().position(|s| s.id == h.id) {
                Some(k) => {
                    if self.hands[k].user != h.user {
                        // Re-assigned to another user: its gestures end and it starts afresh.
                        self.end_hand(h.id, t, events);
                        self.hands[k] = HandState::new(h, t);
                    }
                    self.hands[k].update(h, t, &self.config);
                }
                None if self.hands.len() < MAX_HANDS => {
                    let mut s = HandState::new(h, t);
                    s.update(h, t, &self.config);
                    self.hands.push(s);
                }
                None => {}
            }
        }
        // Hands that are gone end their gestures, after `lost_grace_ms` (a tracker may drop
        // a hand for a frame or two and find it again under its id).
        let mut i = 0;
        while i < self.hands.len() {
            if self.hands[i].seen || t - self.hands[i].last_seen_ms <= self.config.pose.lost_grace_ms {
                i += 1;
            } else {
                let id = self.hands[i].id;
                self.end_hand(id, t, events);
                self.hands.swap_remove(i);
            }
        }
        pair::run(self, frame, t, events);
        single::run(self, frame, t, events);
        self.touches.run(&self.config.touch, frame, touches);
    }

    /// End every continuous gesture the hand takes part in.
    fn end_hand(&mut self, id: u32, t: f64, events: &mut Vec<GestureEvent>) {
        if let Some(h) = self.hands.iter_mut().find(|h| h.id == id) {
            let user = h.user;
            for (kind, a) in [(Kind::Rotate, h.rotate.take()), (Kind::Cursor, h.cursor.take()), (Kind::Letter, h.letter.take())] {
                if let Some(a) = a {
                    let mut e = GestureEvent::new(kind, Phase::End, a.id, user, Hands::one(id), t);
                    if kind == Kind::Letter {
                        e.letter = Some(a.letter);
                    }
                    events.push(e);
                }
            }
        }
        for u in &mut self.users {
            for (kind, p) in [(Kind::Zoom, &mut u.zoom), (Kind::Window, &mut u.window)] {
                if let Some(a) = p.active.filter(|a| a.hands.contains(id)) {
                    events.push(GestureEvent::new(kind, Phase::End, a.id, u.user, a.hands, t));
                    p.active = None;
                }
            }
        }
    }

    /// Gestures in progress (for status displays).
    pub fn active_count(&self) -> usize {
        self.hands.iter().map(|h| h.rotate.is_some() as usize + h.cursor.is_some() as usize + h.letter.is_some() as usize).sum::<usize>()
            + self.users.iter().map(|u| u.zoom.active.is_some() as usize + u.window.active.is_some() as usize).sum::<usize>()
    }
}

#[cfg(test)]
mod tests;

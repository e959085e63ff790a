//! Two-handed gestures of one user: zoom (one finger on each hand, the distance between the
//! hands changes) and window (both hands in the thumb-and-index pose, the span between them
//! grows). Each follows the distance between the palms (steadier than any tip), its rate over
//! the last 200 ms of that distance, and an anchor: the distance where the hands last rested. A gesture begins when the distance has left its anchor by a margin and a
//! ratio, and ends when it rests again (or, for zoom, turns back).

use crate::config::GestureConfig;
use crate::event::{Direction, GestureEvent, Hands, Kind, Phase, Rect};
use crate::hand::HandState;
use crate::input::{FrameInput, HandInput};
use crate::{Gestures, UserState};

#[derive(Debug, Clone, Copy)]
pub(crate) struct PairActive {
    pub id: u32,
    pub hands: Hands,
    pub anchor: f32,
    pub extreme: f32,
    pub direction: Direction,
}

/// Distances kept per pair for the smoothed rate.
const SPAN_HISTORY: usize = 32;

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PairState {
    pub active: Option<PairActive>,
    anchor: Option<(Hands, f32)>,
    rest_since: Option<f64>,
    /// Recent (time, distance) samples, newest at `head - 1`.
    hist: [(f64, f32); SPAN_HISTORY],
    head: usize,
    len: usize,
    /// When the pose was lost while a gesture was active (it ends after `pose_grace_ms`).
    lost_since: Option<f64>,
}

impl PairState {
    /// Record the distance and return its rate of change over the last `RATE_MS` (mm/s):
    /// the palms' filtered velocities still carry the jitter of their centres, which an
    /// instantaneous rate would read as motion.
    fn smoothed_rate(&mut self, t: f64, d: f32) -> f32 {
        const RATE_MS: f64 = 200.0;
        self.hist[self.head] = (t, d);
        self.head = (self.head + 1) % SPAN_HISTORY;
        self.len = (self.len + 1).min(SPAN_HISTORY);
        let mut then = (t, d);
        for k in 1..self.len {
            let s = self.hist[(self.head + SPAN_HISTORY - 1 - k) % SPAN_HISTORY];
            if t - s.0 > RATE_MS {
                break;
            }
            then = s;
        }
        let dt = ((t - then.0) / 1000.0) as f32;
        if dt > 0.05 {
            (d - then.1) / dt
        } else {
            0.0
        }
    }
}

pub(crate) fn input_of(frame: &FrameInput, id: u32) -> Option<&HandInput> {
    frame.hands.iter().find(|h| h.id == id && h.is_finite())
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Distance between the palms, in 3D or in the image plane.
fn distance(a: &HandInput, b: &HandInput, planar: bool) -> f32 {
    let mut d = sub(a.palm_mm, b.palm_mm);
    if planar {
        d[2] = 0.0;
    }
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-3)
}

struct Params {
    min_change: f32,
    min_ratio: f32,
    rest_speed: f32,
    end_rest_ms: f64,
    /// Only growth begins a gesture (window); else both ways (zoom).
    grow_only: bool,
}

enum Step {
    Nothing,
    Begin(PairActive, f32),
    Update(PairActive, f32),
    End(PairActive),
}

/// One frame of one pair state; the pose holds.
fn step(p: &mut PairState, hands: Hands, d: f32, t: f64, prm: &Params, new_id: &mut dyn FnMut() -> u32) -> Step {
    let rate = p.smoothed_rate(t, d);
    let resting = rate.abs() < prm.rest_speed;
    if resting {
        p.rest_since.get_or_insert(t);
    } else {
        p.rest_since = None;
    }
    match p.active {
        None => {
            let anchor = match p.anchor {
                Some((h, a)) if h == hands && !resting => a,
                _ => d,
            };
            p.anchor = Some((hands, anchor));
            let change = d - anchor;
            let grows = change > 0.0;
            if change.abs() >= prm.min_change && change.abs() >= prm.min_ratio * anchor && (grows || !prm.grow_only) {
                let a =
                    PairActive { id: new_id(), hands, anchor, extreme: d, direction: if grows { Direction::In } else { Direction::Out } };
                p.active = Some(a);
                return Step::Begin(a, d);
            }
            Step::Nothing
        }
        Some(mut a) => {
            a.extreme = if a.direction == Direction::In { a.extreme.max(d) } else { a.extreme.min(d) };
            let turned = !prm.grow_only
                && match a.direction {
                    Direction::In => a.extreme - d >= prm.min_change,
                    _ => d - a.extreme >= prm.min_change,
                };
            let rested = p.rest_since.is_some_and(|s| t - s >= prm.end_rest_ms);
            if turned || rested {
                p.active = None;
                // A turn starts the next gesture from the extreme; a rest from here.
                p.anchor = Some((hands, if turned { a.extreme } else { d }));
                return Step::End(a);
            }
            p.active = Some(a);
            Step::Update(a, d)
        }
    }
}

pub(crate) fn run(g: &mut Gestures, frame: &FrameInput, t: f64, events: &mut Vec<GestureEvent>) {
    for h in &mut g.hands {
        h.busy = false;
    }
    for u in &mut g.users {
        u.seen = false;
    }
    let n = g.hands.len();
    for i in 0..n {
        let user = g.hands[i].user;
        // Process each user once, at its first hand.
        if g.hands[..i].iter().any(|h| h.user == user) {
            continue;
        }
        let partner = (i + 1..n).find(|&j| g.hands[j].user == user);
        // A hand missing for a moment (within the grace) leaves its user's gestures as they are.
        if !g.hands[i].seen || partner.is_some_and(|j| !g.hands[j].seen) {
            if let Some(u) = g.users.iter_mut().find(|u| u.user == user) {
                u.seen = true;
            }
            continue;
        }
        let ui = match g.users.iter().position(|u| u.user == user) {
            Some(k) => k,
            None => {
                g.users.push(UserState { user, seen: true, zoom: PairState::default(), window: PairState::default() });
                g.users.len() - 1
            }
        };
        g.users[ui].seen = true;
        let (zoom_pose, window_pose, hands, inputs) = match partner {
            Some(j) => {
                let (a, b) = (&g.hands[i], &g.hands[j]);
                let inputs = input_of(frame, a.id).zip(input_of(frame, b.id));
                (a.count == 1 && b.count == 1, a.in_cursor_pose() && b.in_cursor_pose(), Hands::two(a.id, b.id), inputs)
            }
            None => (false, false, Hands::one(g.hands[i].id), None),
        };
        let mut u = g.users[ui];
        let cfg = g.config;
        let mut next = g.next_id;
        let mut new_id = || {
            let id = next;
            next = next.wrapping_add(1).max(1);
            id
        };
        let pair = Pair { user, t, hands, inputs };
        zoom(&mut u, &cfg, &pair, zoom_pose, &mut new_id, events);
        window(&mut u, &cfg, (&pair, &g.hands), window_pose, &mut new_id, events);
        g.next_id = next;
        let busy = u.zoom.active.is_some() || window_pose;
        g.users[ui] = u;
        if busy {
            if let Some(j) = partner {
                g.hands[i].busy = true;
                g.hands[j].busy = true;
            }
        }
    }
    g.users.retain(|u| u.seen);
}

/// One user's two hands in one frame, as the two-hand recognisers see them.
struct Pair<'a> {
    user: u32,
    t: f64,
    hands: Hands,
    inputs: Option<(&'a HandInput, &'a HandInput)>,
}

/// Zoom: two hands with one finger each move apart (in) or together (out).
fn zoom(
    u: &mut UserState,
    cfg: &GestureConfig,
    pair: &Pair<'_>,
    zoom_pose: bool,
    new_id: &mut dyn FnMut() -> u32,
    events: &mut Vec<GestureEvent>,
) {
    let Pair { user, t, hands, inputs } = *pair;
    match (zoom_pose && cfg.zoom.enabled, inputs) {
        (true, Some((a, b))) => {
            u.zoom.lost_since = None;
            let d = distance(a, b, false);
            let prm = Params {
                min_change: cfg.zoom.min_change_mm,
                min_ratio: cfg.zoom.min_ratio,
                rest_speed: cfg.zoom.rest_speed_mm_s,
                end_rest_ms: cfg.zoom.end_rest_ms,
                grow_only: false,
            };
            let mut emit = |a: PairActive, phase: Phase, d: f32| {
                let mut e = GestureEvent::new(Kind::Zoom, phase, a.id, user, a.hands, t);
                e.direction = Some(a.direction);
                e.scale = Some(d / a.anchor.max(1.0));
                events.push(e);
            };
            match step(&mut u.zoom, hands, d, t, &prm, new_id) {
                Step::Begin(a, d) => emit(a, Phase::Begin, d),
                Step::Update(a, d) => emit(a, Phase::Update, d),
                Step::End(a) => emit(a, Phase::End, a.extreme),
                Step::Nothing => {}
            }
        }
        // The pose lapses (a finger count flickers): the zoom waits `pose_grace_ms`
        // before it ends, with both hands still there.
        (false, Some(_)) if u.zoom.active.is_some() && t - *u.zoom.lost_since.get_or_insert(t) < cfg.pose.pose_grace_ms => {}
        _ => {
            if let Some(a) = u.zoom.active.take() {
                let mut e = GestureEvent::new(Kind::Zoom, Phase::End, a.id, user, a.hands, t);
                e.direction = Some(a.direction);
                e.scale = Some(a.extreme / a.anchor.max(1.0));
                events.push(e);
            }
            u.zoom = PairState::default();
        }
    }
}

/// Window: two cursor hands span a rectangle between their index tips (palms where a tip is
/// missing; `states` holds the hands' gesture states).
fn window(
    u: &mut UserState,
    cfg: &GestureConfig,
    (pair, states): (&Pair<'_>, &[HandState]),
    window_pose: bool,
    new_id: &mut dyn FnMut() -> u32,
    events: &mut Vec<GestureEvent>,
) {
    let Pair { user, t, hands, inputs } = *pair;
    match (window_pose && cfg.window.enabled, inputs) {
        (true, Some((a, b))) => {
            u.window.lost_since = None;
            let d = distance(a, b, true);
            let prm = Params {
                min_change: cfg.window.min_growth_mm,
                min_ratio: cfg.window.min_ratio,
                rest_speed: cfg.window.rest_speed_mm_s,
                end_rest_ms: cfg.window.end_rest_ms,
                grow_only: true,
            };
            // The rectangle between the index tips (palms where a tip is missing).
            let corner = |h: &HandInput| {
                let s = states.iter().find(|s| s.id == h.id).and_then(|s| s.index_tip).map(|(_, p)| p);
                cfg.touch.to_screen_clamped(s.unwrap_or(h.palm_mm))
            };
            let (ca, cb) = (corner(a), corner(b));
            let rect = Rect { x: ca[0].min(cb[0]), y: ca[1].min(cb[1]), w: (ca[0] - cb[0]).abs(), h: (ca[1] - cb[1]).abs() };
            let mut emit = |a: PairActive, phase: Phase| {
                let mut e = GestureEvent::new(Kind::Window, phase, a.id, user, a.hands, t);
                e.rect = Some(rect);
                events.push(e);
            };
            match step(&mut u.window, hands, d, t, &prm, new_id) {
                Step::Begin(a, _) => emit(a, Phase::Begin),
                Step::Update(a, _) => emit(a, Phase::Update),
                Step::End(a) => emit(a, Phase::End),
                Step::Nothing => {}
            }
        }
        (false, Some(_)) if u.window.active.is_some() && t - *u.window.lost_since.get_or_insert(t) < cfg.pose.pose_grace_ms => {}
        _ => {
            if let Some(a) = u.window.active.take() {
                events.push(GestureEvent::new(Kind::Window, Phase::End, a.id, user, a.hands, t));
            }
            u.window = PairState::default();
        }
    }
}

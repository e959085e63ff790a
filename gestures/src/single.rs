//! Single-hand gestures: swipe, push, grasp, rotate, cursor and select, letter.
//!
//! - **swipe**: the palm moved at least `min_distance_mm` along one image axis within
//!   `window_ms`, dominating the other axis and depth, and still moves fast that way. The
//!   user's other hand joins the swipe when it moved the same way; when it moved the
//!   opposite way (hands apart or together) it is no swipe at all.
//! - **push**: the same towards the sensor (or the hand's surface depth, where the palm centre
//!   jitters); its shape is the majority of the finger counts
//!   over its window, and a hand that showed no finger in most of it makes no push.
//! - **grasp**: the steadied count falls to none within `max_close_ms` of an open hand.
//! - **rotate**: the hand's roll (from the persistent tips turning about the palm) leaves
//!   its resting angle by `begin_deg` while the frame still shows `min_fingers` tips; ends
//!   when it rests again or turns back `reverse_deg`.
//! - **cursor and select**: the thumb-and-index pose held makes a cursor under the index tip;
//!   the thumb retracting while the index stays is the select, at the cursor's position,
//!   if most frames of the cursor's life showed the two fingers. The index may be an
//!   extended finger out of view (a hand near the sensor, its index up off the image): the
//!   cursor then stays where the index was last seen.
//! - **letter**: the input letter held with confidence, with hysteresis.

use crate::event::{Direction, GestureEvent, Hands, Kind, Phase, Shape};
use crate::hand::{Active, HandState};
use crate::input::{FrameInput, HandInput};
use crate::pair::input_of;
use crate::Gestures;

fn norm2(x: f32, y: f32) -> f32 {
    (x * x + y * y).sqrt()
}

/// A swipe the hand's recent motion makes, if any: direction and the displacement vector.
fn swipe_motion(h: &HandState, vel: [f32; 3], cfg: &crate::config::SwipeConfig) -> Option<(Direction, [f32; 3])> {
    if h.history_ms() < 0.5 * cfg.window_ms {
        return None;
    }
    let (now, then) = (h.now(), h.back(cfg.window_ms));
    let d = [now.palm[0] - then.palm[0], now.palm[1] - then.palm[1], now.palm[2] - then.palm[2]];
    // The speed over the last `speed_window_ms`, or the tracker's velocity before there is
    // that much history.
    let recent = h.back(cfg.speed_window_ms);
    let span = ((now.t_ms - recent.t_ms) / 1000.0) as f32;
    let vel = if span > 0.5 * (cfg.speed_window_ms / 1000.0) as f32 {
        [(now.palm[0] - recent.palm[0]) / span, (now.palm[1] - recent.palm[1]) / span, (now.palm[2] - recent.palm[2]) / span]
    } else {
        vel
    };
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    let axis = if ax >= ay { 0 } else { 1 };
    // One step carrying most of the motion is a tracking glitch, not a stroke, unless the
    // tips flowed the same way, nearly as far, in many steps: the palm centre caught up with
    // a hand that really moved (it slid between palm and wrist, the fingers did not). The
    // stroke's speed is then the tips' (the palm's came in one step, maybe before it).
    let total = d[axis].abs();
    let mut vel = vel;
    if h.max_step(cfg.window_ms, axis) > cfg.max_step_fraction * total {
        let flow = now.flow[axis] - then.flow[axis];
        let witnessed = cfg.tips_witness
            && flow * d[axis] > 0.0
            && flow.abs() >= cfg.witness_agreement * total
            && h.max_flow_step(cfg.window_ms, axis) <= cfg.max_step_fraction * flow.abs();
        if !witnessed || span <= 0.0 {
            return None;
        }
        vel[axis] = (now.flow[axis] - recent.flow[axis]) / span;
    }
    let dir = if axis == 0 {
        if ax < cfg.min_distance_mm || ax < cfg.dominance * ay || ax < cfg.dominance * az || vel[0].abs() < cfg.min_speed_mm_s {
            return None;
        }
        if d[0].signum() != vel[0].signum() {
            return None;
        }
        if d[0] > 0.0 {
            Direction::Left
        } else {
            Direction::Right
        }
    } else {
        if ay < cfg.min_distance_vertical_mm || ay < cfg.dominance * ax || ay < cfg.dominance * az || vel[1].abs() < cfg.min_speed_mm_s {
            return None;
        }
        if d[1].signum() != vel[1].signum() {
            return None;
        }
        if d[1] < 0.0 {
            Direction::Up
        } else {
            Direction::Down
        }
    };
    Some((dir, d))
}

/// Displacement of a hand over the swipe window along the direction's axis, signed so that
/// positive is that direction.
fn along(h: &HandState, dir: Direction, window_ms: f64) -> f32 {
    let (now, then) = (h.now(), h.back(window_ms));
    match dir {
        Direction::Left => now.palm[0] - then.palm[0],
        Direction::Right => then.palm[0] - now.palm[0],
        Direction::Up => then.palm[1] - now.palm[1],
        _ => now.palm[1] - then.palm[1],
    }
}

/// One hand in one frame, as each recogniser sees it.
#[derive(Clone, Copy)]
struct Turn<'a> {
    /// Its index in `Gestures::hands`.
    i: usize,
    id: u32,
    user: u32,
    input: &'a HandInput,
    frame: &'a FrameInput,
    vel: [f32; 3],
    /// The palm's speed in the image plane (mm/s).
    speed: f32,
    t: f64,
}

pub(crate) fn run(g: &mut Gestures, frame: &FrameInput, t: f64, events: &mut Vec<GestureEvent>) {
    for i in 0..g.hands.len() {
        let id = g.hands[i].id;
        let Some(input) = input_of(frame, id) else { continue };
        let vel = input.palm_vel_mm_s;
        let turn = Turn { i, id, user: g.hands[i].user, input, frame, vel, speed: norm2(vel[0], vel[1]), t };
        swipe(g, &turn, events);
        push(g, &turn, events);
        grasp(g, &turn, events);
        rotate(g, &turn, events);
        cursor(g, &turn, events);
        letter(g, &turn, events);
    }
}

/// Swipe: see the module doc.
fn swipe(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, vel, speed, t, .. } = *turn;
    let n = g.hands.len();
    let cfg = &g.config;
    {
        let h = &mut g.hands[i];
        if speed < cfg.swipe.rest_speed_mm_s {
            let s = *h.slow_since.get_or_insert(t);
            if t - s >= 100.0 {
                h.rested_since_swipe = true;
            }
        } else {
            h.slow_since = None;
        }
    }
    if cfg.swipe.enabled && !g.hands[i].busy {
        let h = &g.hands[i];
        if let Some((dir, _)) = swipe_motion(h, vel, &cfg.swipe) {
            let cooled = t - h.last_swipe_ms >= cfg.swipe.cooldown_ms;
            let returning =
                h.last_swipe_dir == Some(dir.opposite()) && !h.rested_since_swipe && t - h.last_swipe_ms < cfg.swipe.return_block_ms;
            let partner = (0..n).find(|&j| j != i && g.hands[j].user == user);
            let partner_along = partner.map(|j| along(&g.hands[j], dir, cfg.swipe.window_ms));
            let threshold = cfg.swipe.partner_fraction * cfg.swipe.min_distance_mm;
            let opposed = partner_along.is_some_and(|a| a <= -threshold);
            // The partner swiped this way a moment ago, before this hand had moved far
            // enough to be named in it: this hand completes that stroke, not a new one.
            let joined_late = partner
                .is_some_and(|j| g.hands[j].last_swipe_dir == Some(dir) && t - g.hands[j].last_swipe_ms <= cfg.swipe.partner_join_ms);
            if joined_late {
                g.hands[i].swiped(t, dir);
            } else if cooled && !returning && !opposed {
                let joined = partner.filter(|_| partner_along.is_some_and(|a| a >= threshold));
                let hands = match joined {
                    Some(j) => Hands::two(id, g.hands[j].id),
                    None => Hands::one(id),
                };
                let gid = g.new_id();
                let mut e = GestureEvent::new(Kind::Swipe, Phase::Instant, gid, user, hands, t);
                e.direction = Some(dir);
                events.push(e);
                for k in std::iter::once(i).chain(joined) {
                    g.hands[k].swiped(t, dir);
                }
            }
        }
    }
}

/// Push: see the module doc.
fn push(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, input, vel, t, .. } = *turn;
    let cfg = &g.config;
    if cfg.push.enabled && t - g.hands[i].last_push_ms >= cfg.push.cooldown_ms && g.hands[i].history_ms() >= 0.5 * cfg.push.window_ms {
        let h = &g.hands[i];
        let (now, then) = (h.now(), h.back(cfg.push.window_ms));
        let dz = now.palm[2] - then.palm[2];
        let lateral = norm2(now.palm[0] - then.palm[0], now.palm[1] - then.palm[1]);
        // A push goes one way: a palm depth that jumps back and forth (the palm centre
        // landing on curled fingers and off again) travels much further than it gets.
        let measured = now.depth.is_finite() && then.depth.is_finite();
        let surface = then.depth - now.depth;
        let glitch = h.max_lone_step(cfg.push.window_ms, cfg.push.step_follow) > cfg.push.max_step_fraction * -dz
            || h.path(cfg.push.window_ms, 2) > cfg.push.max_path_ratio * -dz
            // The whole hand approaches too, where its surface depth is measured.
            || (measured && surface < cfg.push.min_hand_fraction * -dz);
        // The same on the hand's surface depth, which a palm centre jumping about (a hand
        // so near the sensor that it fills the image) does not move: the surface
        // approached far and one way, in several steps, and the palm came along.
        let surface_push = measured && {
            let (step, path) = h.surface_motion(cfg.push.window_ms);
            surface >= cfg.push.min_distance_mm
                && path <= cfg.push.max_path_ratio * surface
                && step <= cfg.push.max_step_fraction * surface
                && -dz >= cfg.push.surface_agreement * surface
                && -dz * cfg.push.surface_agreement <= surface
        };
        // Where the palm's motion is a glitch, the surface's carries the push.
        let (dz, glitch) = if glitch && surface_push { (-surface, false) } else { (dz, glitch) };
        // A hand that was open and now looks closed is grasping: its palm centre moves
        // onto the fist, which is nearer the sensor than the open palm, and its curled
        // fingers bring its surface nearer too. One motion, one gesture: the grasp.
        // So is one that goes from open to pointing: curling its fingers moves its palm
        // centre and surface nearer too.
        let closing = (now.fist || now.raw <= 1) && then.raw >= cfg.push.open_min_fingers;
        if -dz >= cfg.push.min_distance_mm
            && -vel[2] >= cfg.push.min_speed_mm_s
            && -dz >= cfg.push.dominance * lateral
            && !glitch
            && !closing
        {
            let shape_of = |c: u8| {
                if c >= cfg.push.open_min_fingers {
                    Some(Shape::Open)
                } else if c == 1 {
                    Some(Shape::Point)
                } else {
                    None
                }
            };
            // The shape the hand showed over the window, by majority of the reported counts:
            // a count that flickers (4, 6, 4, 5, ...) never holds long enough to be the
            // steadied count, which then still says what the hand showed before.
            let open = cfg.push.open_min_fingers;
            let (frames, opens) = h.raw_counts(cfg.push.window_ms, |c| c >= open);
            let (_, points) = h.raw_counts(cfg.push.window_ms, |c| c == 1);
            let (_, fists) = h.raw_counts(cfg.push.window_ms, |c| c == 0);
            let voted = if 2 * opens > frames {
                Some(Shape::Open)
            } else if 2 * points > frames {
                Some(Shape::Point)
            } else {
                None
            };
            // A hand that showed no finger in most of the window is a fist (or lost its
            // fingers): neither an open push nor a pointing one, whatever it showed before.
            let fallback = if 2 * fists > frames { None } else { shape_of(then.count).or(shape_of(now.count)) };
            if let Some(shape) = voted.or(fallback) {
                let at = if shape == Shape::Point { h.index_tip.map(|(_, p)| p).or(input.tips.first().map(|t| t.pos_mm)) } else { None };
                let p = at.unwrap_or(input.palm_mm);
                let (pos, gid) = (cfg.touch.to_screen_clamped(p), g.new_id());
                let mut e = GestureEvent::new(Kind::Push, Phase::Instant, gid, user, Hands::one(id), t);
                e.shape = Some(shape);
                e.position = Some(pos);
                e.position_mm = Some(p);
                events.push(e);
                g.hands[i].last_push_ms = t;
            }
        }
    }
}

/// Grasp: closed = every frame of a short window shows no tip or one tip near the palm (a
/// fist's count flickers between none and one; a pointing index is far out).
fn grasp(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, input, frame, t, .. } = *turn;
    let cfg = &g.config;
    {
        let (all, n) = g.hands[i].closed_over(cfg.grasp.closed_window_ms);
        let closed = n >= 2 && all;
        let was_closed = std::mem::replace(&mut g.hands[i].was_closed, closed);
        // A weakly open hand (see `GraspConfig::weak_open_fingers`) must stay closed longer.
        let weak_ms = cfg.grasp.weak_closed_ms;
        let (weak_all, weak_n) = g.hands[i].closed_over(weak_ms);
        let weak_closed = weak_ms > 0.0 && weak_n >= 2 && weak_all;
        let was_weak_closed = std::mem::replace(&mut g.hands[i].was_weak_closed, weak_closed);
        let h = &g.hands[i];
        let near = cfg.grasp.near_hand_mm;
        let crowded = near > 0.0
            && frame.hands.iter().any(|o| {
                o.id != id && {
                    let (a, b) = (o.palm_mm, input.palm_mm);
                    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2) < near * near
                }
            });
        let strict = closed && !was_closed && t - h.last_open_ms <= cfg.grasp.max_close_ms && h.last_open_ms > h.last_grasp_ms;
        let weak = weak_closed
            && !was_weak_closed
            // ...closing at once: its closed run began within `closed_window_ms` of its
            // last open frame (a hand curling slowly from relaxed lingers on the way).
            && t - h.last_weak_open_ms <= weak_ms + cfg.grasp.closed_window_ms
            // ...from the open count itself: the last frame before the closed run that
            // showed a finger showed about `weak_open_fingers` (a slow curl passes through
            // two and one).
            && h.last_shown_before(weak_ms).is_some_and(|s| s.raw as f32 >= cfg.grasp.weak_open_fingers - 0.5)
            && h.last_weak_open_ms > h.last_grasp_ms
            // (Its closed run is longer, so is its quiet time after a push; see below.)
            && t - h.last_push_ms >= cfg.grasp.after_push_ms + (weak_ms - cfg.grasp.closed_window_ms).max(0.0);
        if cfg.grasp.enabled
            && (strict || weak)
            && !crowded
            && t - h.last_grasp_ms >= cfg.grasp.cooldown_ms
            // A hand pushed up to the sensor loses its fingers off the image or into
            // each other, which looks like closing: the push was the gesture.
            && t - h.last_push_ms >= cfg.grasp.after_push_ms
        {
            let gid = g.new_id();
            let mut e = GestureEvent::new(Kind::Grasp, Phase::Instant, gid, user, Hands::one(id), t);
            e.position = Some(g.config.touch.to_screen_clamped(input.palm_mm));
            e.position_mm = Some(input.palm_mm);
            events.push(e);
            g.hands[i].last_grasp_ms = t;
        }
    }
}

/// Rotate: see the module doc.
fn rotate(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, speed, t, .. } = *turn;
    let cfg = g.config.rotate;
    let mut new_id = g.next_id;
    {
        let h = &mut g.hands[i];
        let resting = h.roll_rate_deg_s.abs() < cfg.rest_speed_deg_s;
        if h.roll_valid && resting {
            h.roll_rest_since.get_or_insert(t);
        } else {
            h.roll_rest_since = None;
        }
        match h.rotate {
            None => {
                if !h.roll_valid || resting || h.rotate.is_some() {
                    h.roll_anchor = h.roll_deg;
                    h.roll_path = 0.0;
                }
                let turned = h.roll_deg - h.roll_anchor;
                // A turn goes one way: a roll that jitters back and forth (a far hand's
                // palm centre jumping) travels much further than it gets.
                let one_way = h.roll_path <= cfg.max_path_ratio * turned.abs();
                // The fingers are still out: a hand curling them moves its remaining tips
                // about the palm, which reads as a turn.
                let open = h.now().raw >= cfg.min_fingers;
                if cfg.enabled
                    && h.roll_valid
                    && open
                    && !h.busy
                    && turned.abs() >= cfg.begin_deg
                    && speed < cfg.max_palm_speed_mm_s
                    && one_way
                {
                    let a = Active { id: new_id, since_ms: t, anchor: h.roll_anchor, tip: 0, letter: ' ' };
                    new_id = new_id.wrapping_add(1).max(1);
                    h.rotate = Some(a);
                    h.roll_extreme = h.roll_deg;
                    let mut e = GestureEvent::new(Kind::Rotate, Phase::Begin, a.id, user, Hands::one(id), t);
                    e.direction = Some(if turned > 0.0 { Direction::Ccw } else { Direction::Cw });
                    e.angle_deg = Some(turned);
                    events.push(e);
                }
            }
            Some(a) => {
                let turned = h.roll_deg - a.anchor;
                let rested = h.roll_rest_since.is_some_and(|s| t - s >= cfg.end_rest_ms);
                let lost = h.roll_invalid_since.is_some_and(|s| t - s >= cfg.end_rest_ms);
                // The furthest the hand turned, and whether it has turned back far since.
                let sign = (h.roll_extreme - a.anchor).signum();
                if (h.roll_deg - h.roll_extreme) * sign > 0.0 {
                    h.roll_extreme = h.roll_deg;
                }
                let reversed = cfg.reverse_deg > 0.0 && (h.roll_extreme - h.roll_deg) * sign >= cfg.reverse_deg;
                let phase = if rested || lost || reversed || h.busy { Phase::End } else { Phase::Update };
                let mut e = GestureEvent::new(Kind::Rotate, phase, a.id, user, Hands::one(id), t);
                e.direction = Some(if turned > 0.0 { Direction::Ccw } else { Direction::Cw });
                e.angle_deg = Some(turned);
                events.push(e);
                if phase == Phase::End {
                    h.rotate = None;
                    if reversed && !(rested || lost || h.busy) {
                        // The turn back counts from where the hand turned it.
                        h.roll_anchor = h.roll_extreme;
                        h.roll_path = (h.roll_deg - h.roll_extreme).abs();
                    } else {
                        h.roll_anchor = h.roll_deg;
                        h.roll_path = 0.0;
                    }
                }
            }
        }
    }
    g.next_id = new_id;
}

/// Cursor and select: see the module doc.
fn cursor(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, input, t, .. } = *turn;
    let n = g.hands.len();
    let cfg = &g.config;
    let partner_pose = (0..n).any(|j| j != i && g.hands[j].user == user && g.hands[j].in_cursor_pose());
    {
        let h = &g.hands[i];
        let pos_mm = h.index_tip.map(|(_, p)| p);
        match h.cursor {
            None => {
                let ready = h.pose_since.is_some_and(|s| t - s >= cfg.cursor.begin_hold_ms);
                if cfg.cursor.enabled && ready && !h.busy && !partner_pose {
                    if let Some((tip, p)) = h.index_tip {
                        let gid = g.new_id();
                        let mut e = GestureEvent::new(Kind::Cursor, Phase::Begin, gid, user, Hands::one(id), t);
                        e.position = Some(g.config.touch.to_screen_clamped(p));
                        e.position_mm = Some(p);
                        events.push(e);
                        g.hands[i].cursor = Some(Active { id: gid, since_ms: t, anchor: 0.0, tip, letter: ' ' });
                    }
                }
            }
            Some(a) => {
                // The cursor lives while the pose holds, and while the thumb folds in
                // (two tips still, the index among them, the angle closing).
                let index_here =
                    input.tips.iter().any(|tp| tp.id == a.tip) || (a.tip == crate::hand::UNSEEN_TIP && !input.unseen_mm.is_empty());
                let folding = h.count == 2 && index_here;
                if (h.in_cursor_pose() || folding) && !h.busy && !partner_pose {
                    // The index found again under a new track (after running off the
                    // image, or a tracker swap) is the cursor's index from now on.
                    if let Some((tip, _)) = h.index_tip.filter(|&(tip, _)| tip != a.tip) {
                        g.hands[i].cursor = Some(Active { tip, ..a });
                    }
                    let mut e = GestureEvent::new(Kind::Cursor, Phase::Update, a.id, user, Hands::one(id), t);
                    if let Some(p) = pos_mm {
                        e.position = Some(cfg.touch.to_screen_clamped(p));
                        e.position_mm = Some(p);
                    }
                    events.push(e);
                } else {
                    // The pose is gone: a select, if the thumb retracted while the hand was
                    // steady (`selects`).
                    let mut end = GestureEvent::new(Kind::Cursor, Phase::End, a.id, user, Hands::one(id), t);
                    if let Some(p) = pos_mm {
                        end.position = Some(cfg.touch.to_screen_clamped(p));
                        end.position_mm = Some(p);
                    }
                    if selects(h, a, input, t, &cfg.cursor) && !h.busy && !partner_pose {
                        let gid = g.new_id();
                        let mut e = GestureEvent::new(Kind::Select, Phase::Instant, gid, user, Hands::one(id), t);
                        e.position = end.position;
                        e.position_mm = end.position_mm;
                        events.push(e);
                    }
                    events.push(end);
                    g.hands[i].cursor = None;
                }
            }
        }
    }
}

/// Whether the end of cursor `a`, its pose gone, is a select: the thumb retracted (one
/// finger left, the index still tracked, or the one finger left unseen: an index that ran
/// off the image, the thumb having been the tip in view) while the hand was steady.
fn selects(h: &HandState, a: Active, input: &HandInput, t: f64, cfg: &crate::config::CursorConfig) -> bool {
    let index_off = input.tips.is_empty() && input.extended == 1;
    let index_stays = h.count == 1 && (index_off || input.tips.iter().any(|tp| tp.id == a.tip));
    let long = t - a.since_ms >= cfg.min_cursor_ms;
    // Steady: the palm's net motion over the last 150 ms (robust to the
    // frame-to-frame jitter a velocity estimate amplifies), measured from
    // the window's oldest frame or, if that one glitched (the palm centre
    // jumping for a frame), from the next. A history shorter than half of
    // that (just restarted by a tracker swap, whose new hand changed the
    // pose) shows no steadiness.
    let now = h.now();
    let slow = |then: crate::hand::Sample| {
        let span = now.t_ms - then.t_ms;
        let dt = (span / 1000.0).max(1e-3) as f32;
        span >= 75.0 && norm2(now.palm[0] - then.palm[0], now.palm[1] - then.palm[1]) / dt <= cfg.max_select_speed_mm_s
    };
    let then = h.back(150.0);
    let steady = slow(then) || slow(h.back(now.t_ms - then.t_ms - 1.0));
    // The pose was held: most frames of the cursor's life, before the
    // thumb's last 100 ms, showed two tips. A second tip that flickers in
    // and out (a resting hand's knuckle) makes a cursor, but no select.
    let life = t - a.since_ms;
    let (all, twos) = h.raw_counts(life, |c| c == 2);
    let (last, last_twos) = h.raw_counts(100.0, |c| c == 2);
    index_stays && long && steady && held_before((all, twos), (last, last_twos))
}

/// Whether most frames of a window, before its last part, showed the pose: `(frames, hits)`
/// over the whole window and over its last part. A window shorter than its last part (a
/// cursor younger than 100 ms) has no frames before it, so the pose was not held.
fn held_before(whole: (usize, usize), last: (usize, usize)) -> bool {
    let frames = whole.0.saturating_sub(last.0);
    let hits = whole.1.saturating_sub(last.1);
    2 * hits > frames
}

/// Letter: the input letter held with confidence, with hysteresis.
fn letter(g: &mut Gestures, turn: &Turn<'_>, events: &mut Vec<GestureEvent>) {
    let Turn { i, id, user, input, speed, t, .. } = *turn;
    let cfg = g.config.letter;
    let held = input.letter.filter(|l| l.confidence.is_finite() && l.letter.is_ascii_alphabetic());
    let still = speed <= cfg.max_speed_mm_s;
    let mut new_id = g.next_id;
    {
        let h = &mut g.hands[i];
        // The candidate: the letter currently read with confidence.
        match held.filter(|l| l.confidence >= cfg.on_confidence && still) {
            Some(l) => match h.letter_candidate {
                Some((c, _)) if c == l.letter => {}
                _ => h.letter_candidate = Some((l.letter, t)),
            },
            None => h.letter_candidate = None,
        }
        if let Some(a) = h.letter {
            let keeps = held.is_some_and(|l| l.letter == a.letter && l.confidence >= cfg.off_confidence);
            if keeps {
                h.letter_off_since = None;
            } else {
                h.letter_off_since.get_or_insert(t);
            }
            let released = h.letter_off_since.is_some_and(|s| t - s >= cfg.release_ms);
            let replaced = h.letter_candidate.is_some_and(|(c, s)| c != a.letter && t - s >= cfg.hold_ms);
            if released || replaced || !cfg.enabled {
                let mut e = GestureEvent::new(Kind::Letter, Phase::End, a.id, user, Hands::one(id), t);
                e.letter = Some(a.letter);
                events.push(e);
                h.letter = None;
                h.letter_off_since = None;
            }
        }
        if h.letter.is_none() && cfg.enabled {
            if let Some((c, s)) = h.letter_candidate {
                if t - s >= cfg.hold_ms {
                    let a = Active { id: new_id, since_ms: t, anchor: 0.0, tip: 0, letter: c };
                    new_id = new_id.wrapping_add(1).max(1);
                    let mut e = GestureEvent::new(Kind::Letter, Phase::Begin, a.id, user, Hands::one(id), t);
                    e.letter = Some(c);
                    e.confidence = held.map(|l| l.confidence);
                    events.push(e);
                    h.letter = Some(a);
                }
            }
        }
    }
    g.next_id = new_id;
}

#[cfg(test)]
mod tests {
    use super::held_before;

    #[test]
    fn a_pose_held_before_the_last_part_of_its_window() {
        // 30 frames, 3 in the last part; 20 of the 27 before it showed the pose.
        assert!(held_before((30, 22), (3, 2)));
        assert!(!held_before((30, 12), (3, 2)));
        // A cursor younger than the last part: more frames in the part than in the whole
        // life (no underflow, and no held pose).
        assert!(!held_before((2, 2), (3, 3)));
        assert!(!held_before((0, 0), (0, 0)));
    }
}

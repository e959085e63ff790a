//! Recognisers on hand-built tracks: each fires on its motion and not on the near misses.
#![allow(clippy::cloned_ref_to_slice_refs)]

use super::*;
use crate::config::TouchConfig;
use proptest::prelude::*;

const DT: f64 = 1000.0 / 30.0;

/// A hand-built hand: position, velocity from the previous frame, tips at given angles
/// (degrees in the image plane, 0 = pointing up) and distance from the palm.
#[derive(Clone)]
struct H {
    id: u32,
    user: u32,
    palm: [f32; 3],
    tips: Vec<(f32, f32)>,
    letter: Option<(char, f32)>,
}

fn hand(id: u32, palm: [f32; 3], fingers: usize) -> H {
    let fan = [-60.0, -25.0, -5.0, 15.0, 35.0];
    H { id, user: 0, palm, tips: fan.iter().take(fingers).map(|&a| (a, 90.0)).collect(), letter: None }
}

struct Run {
    g: Gestures,
    t: f64,
    prev: Vec<H>,
    events: Vec<GestureEvent>,
    all: Vec<GestureEvent>,
    touches: Vec<Touch>,
    frame: FrameInput,
    /// The extent every hand reports, if any.
    extent: Option<f32>,
    /// The tracker's closed-hand view every hand reports, if any.
    closed: Option<bool>,
    /// The mean surface depth every hand reports, as a function of its palm's depth, if any.
    depth: Option<fn(f32) -> f32>,
}

impl Run {
    fn new() -> Self {
        Run {
            g: Gestures::new(GestureConfig::default()),
            t: 0.0,
            prev: Vec::new(),
            events: Vec::new(),
            all: Vec::new(),
            touches: Vec::new(),
            frame: FrameInput::default(),
            extent: None,
            closed: None,
            depth: None,
        }
    }
    fn step(&mut self, hands: &[H]) {
        self.frame.t_ms = self.t;
        self.frame.hands.clear();
        for h in hands {
            let v = match self.prev.iter().find(|p| p.id == h.id) {
                Some(p) => [0, 1, 2].map(|k| (h.palm[k] - p.palm[k]) / (DT as f32 / 1000.0)),
                None => [0.0; 3],
            };
            let tips = h
                .tips
                .iter()
                .enumerate()
                .map(|(k, &(a, r))| TipInput { id: h.id * 100 + k as u32, pos_mm: tip_pos(h.palm, a, r), finger: None })
                .collect::<Vec<_>>();
            self.frame.hands.push(HandInput {
                id: h.id,
                user: h.user,
                side: None,
                palm_mm: h.palm,
                palm_vel_mm_s: v,
                extended: tips.len() as u8,
                unseen_mm: Vec::new(),
                closed: self.closed,
                extent_mm: self.extent,
                depth_mm: self.depth.map(|f| f(h.palm[2])),
                tips,
                joints: None,
                letter: h.letter.map(|(letter, confidence)| LetterInput { letter, confidence }),
            });
        }
        self.g.process(&self.frame, &mut self.events, &mut self.touches);
        self.all.extend_from_slice(&self.events);
        self.prev = hands.to_vec();
        self.t += DT;
    }
    /// Hold these hands for `ms`.
    fn hold(&mut self, hands: &[H], ms: f64) {
        for _ in 0..(ms / DT).round() as usize {
            self.step(hands);
        }
    }
    /// Move hand 0 (and the others with it, by `f`) over `ms`, smooth-step.
    fn motion(&mut self, ms: f64, mut f: impl FnMut(f32) -> Vec<H>) {
        let n = (ms / DT).round().max(1.0) as usize;
        for i in 1..=n {
            let u = i as f32 / n as f32;
            let s = u * u * (3.0 - 2.0 * u);
            let hs = f(s);
            self.step(&hs);
        }
    }
    /// Process `self.frame` as a test edited it, and advance the clock a frame.
    fn again(&mut self) {
        self.g.process(&self.frame, &mut self.events, &mut self.touches);
        self.all.extend_from_slice(&self.events);
        self.t += DT;
    }
    fn onsets(&self, kind: Kind) -> Vec<GestureEvent> {
        self.all.iter().filter(|e| e.kind == kind && e.is_onset()).copied().collect()
    }
}

/// A tip `r` mm from `palm` at `deg` degrees in the image plane (0 = up), 10 mm nearer.
fn tip_pos(palm: [f32; 3], deg: f32, r: f32) -> [f32; 3] {
    let a = deg.to_radians();
    [palm[0] + r * a.sin(), palm[1] - r * a.cos(), palm[2] - 10.0]
}

fn at(mut h: H, dx: f32, dy: f32, dz: f32) -> H {
    h.palm = [h.palm[0] + dx, h.palm[1] + dy, h.palm[2] + dz];
    h
}

/// `h` with every tip turned by `deg` about the palm (the hand's roll).
fn turned(mut h: H, deg: f32) -> H {
    for t in &mut h.tips {
        t.0 += deg;
    }
    h
}

const HOME: [f32; 3] = [0.0, 0.0, 600.0];

#[test]
fn swipes_in_every_direction_and_not_the_return() {
    for (dx, dy, dir) in
        [(220.0, 0.0, Direction::Left), (-220.0, 0.0, Direction::Right), (0.0, -140.0, Direction::Up), (0.0, 140.0, Direction::Down)]
    {
        let mut r = Run::new();
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 500.0);
        r.motion(280.0, |s| vec![at(h.clone(), dx * s, dy * s, 0.0)]);
        // An immediate return at a moderate speed.
        r.motion(500.0, |s| vec![at(h.clone(), dx * (1.0 - s), dy * (1.0 - s), 0.0)]);
        r.hold(&[h.clone()], 500.0);
        let s = r.onsets(Kind::Swipe);
        assert_eq!(s.len(), 1, "{dir:?}: {s:?}");
        assert_eq!(s[0].direction, Some(dir));
        // Recognised within 150 ms of the start of the stroke (which began at 500 ms).
        assert!(s[0].t_ms - 500.0 <= 150.0, "{dir:?} latency {}", s[0].t_ms - 500.0);
    }
}

#[test]
fn slow_motion_and_a_single_glitch_are_not_swipes() {
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 300.0);
    r.motion(1500.0, |s| vec![at(h.clone(), 220.0 * s, 0.0, 0.0)]);
    // A tracking glitch: the palm jumps 150 mm for one frame.
    r.step(&[at(h.clone(), 370.0, 0.0, 0.0)]);
    r.hold(&[at(h.clone(), 220.0, 0.0, 0.0)], 500.0);
    assert!(r.onsets(Kind::Swipe).is_empty(), "{:?}", r.onsets(Kind::Swipe));
}

#[test]
fn a_swipe_whose_palm_catches_up_in_one_step_is_carried_by_its_tips() {
    // A swipe up of 150 mm over 270 ms. The tracker's palm centre stays on the wrist for the
    // first half and then catches up in one 90 mm step (it slid between wrist and palm); the
    // tips, tracked from frame to frame, move smoothly all the way. The tips witness the
    // stroke. The same palm path with the tips riding on the palm is a glitch, no swipe.
    for (tips_smooth, swipes) in [(true, 1), (false, 0)] {
        let mut r = Run::new();
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 500.0);
        let n = 8;
        for i in 1..=n {
            let u = i as f32 / n as f32;
            let real = -150.0 * u * u * (3.0 - 2.0 * u);
            let palm_dy = if i < n / 2 { 0.0 } else { real };
            let mut hi = at(h.clone(), 0.0, palm_dy, 0.0);
            if tips_smooth {
                // Each tip where the real hand puts it, relative to the lagging palm.
                let (palm, real_palm) = (hi.palm, at(h.clone(), 0.0, real, 0.0).palm);
                hi.tips = h
                    .tips
                    .iter()
                    .map(|&(a, rr)| {
                        let p = tip_pos(real_palm, a, rr);
                        let (vx, vy) = (p[0] - palm[0], p[1] - palm[1]);
                        (vx.atan2(-vy).to_degrees(), vx.hypot(vy))
                    })
                    .collect();
            }
            r.step(&[hi]);
        }
        r.hold(&[at(h.clone(), 0.0, -150.0, 0.0)], 600.0);
        let sw = r.onsets(Kind::Swipe);
        assert_eq!(sw.len(), swipes, "tips smooth {tips_smooth}: {sw:?}");
        if swipes == 1 {
            assert_eq!(sw[0].direction, Some(Direction::Up));
        }
    }
}

#[test]
fn two_hands_swipe_together_as_one_event() {
    let mut r = Run::new();
    let (a, mut b) = (hand(1, [-150.0, 0.0, 600.0], 5), hand(2, [150.0, 0.0, 600.0], 5));
    b.user = 0;
    r.hold(&[a.clone(), b.clone()], 400.0);
    r.motion(280.0, |s| vec![at(a.clone(), 220.0 * s, 0.0, 0.0), at(b.clone(), 220.0 * s, 0.0, 0.0)]);
    r.hold(&[at(a.clone(), 220.0, 0.0, 0.0), at(b.clone(), 220.0, 0.0, 0.0)], 400.0);
    let s = r.onsets(Kind::Swipe);
    assert_eq!(s.len(), 1, "{s:?}");
    assert_eq!(s[0].hands.as_slice().len(), 2);
}

#[test]
fn a_hand_swiping_just_after_its_partner_joins_the_partners_swipe() {
    // The user's second hand lags the first by 130 ms: when the first swipe fires, the second
    // has not moved far enough to be named in it, and it completes the same stroke a few
    // frames later. One motion, one event.
    let mut r = Run::new();
    let (a, mut b) = (hand(1, [-150.0, 0.0, 600.0], 5), hand(2, [150.0, 0.0, 600.0], 5));
    b.user = 0;
    r.hold(&[a.clone(), b.clone()], 400.0);
    let n = 13;
    for i in 1..=n {
        let ease = |u: f32| {
            let u = u.clamp(0.0, 1.0);
            u * u * (3.0 - 2.0 * u)
        };
        let u = i as f32 / (n - 4) as f32;
        let ub = (i as f32 - 4.0) / (n - 4) as f32;
        r.step(&[at(a.clone(), 220.0 * ease(u), 0.0, 0.0), at(b.clone(), 220.0 * ease(ub), 0.0, 0.0)]);
    }
    r.hold(&[at(a.clone(), 220.0, 0.0, 0.0), at(b.clone(), 220.0, 0.0, 0.0)], 400.0);
    let s = r.onsets(Kind::Swipe);
    assert_eq!(s.len(), 1, "{s:?}");
}

#[test]
fn zoom_in_and_out_and_no_swipes_from_it() {
    let mut r = Run::new();
    let (a, b) = (hand(1, [-70.0, 0.0, 600.0], 1), hand(2, [70.0, 0.0, 600.0], 1));
    r.hold(&[a.clone(), b.clone()], 500.0);
    // Fast enough that each hand alone would be a swipe.
    r.motion(300.0, |s| vec![at(a.clone(), -110.0 * s, 0.0, 0.0), at(b.clone(), 110.0 * s, 0.0, 0.0)]);
    r.hold(&[at(a.clone(), -110.0, 0.0, 0.0), at(b.clone(), 110.0, 0.0, 0.0)], 600.0);
    r.motion(600.0, |s| vec![at(a.clone(), -110.0 * (1.0 - s), 0.0, 0.0), at(b.clone(), 110.0 * (1.0 - s), 0.0, 0.0)]);
    r.hold(&[a.clone(), b.clone()], 600.0);
    let z = r.onsets(Kind::Zoom);
    assert_eq!(z.iter().map(|e| e.direction).collect::<Vec<_>>(), vec![Some(Direction::In), Some(Direction::Out)], "{z:?}");
    assert!(r.onsets(Kind::Swipe).is_empty());
    // Updates carry the scale: above 1 while zooming in.
    let up = r.all.iter().find(|e| e.kind == Kind::Zoom && e.phase == Phase::Update).expect("updates");
    assert!(up.scale.expect("scale") > 1.0);
    // Each begin has its end.
    assert_eq!(r.all.iter().filter(|e| e.kind == Kind::Zoom && e.phase == Phase::End).count(), 2);
}

#[test]
fn zoom_needs_two_hands_with_one_finger_each() {
    for fingers in [5, 2] {
        let mut r = Run::new();
        let (a, b) = (hand(1, [-70.0, 0.0, 600.0], fingers), hand(2, [70.0, 0.0, 600.0], fingers));
        r.hold(&[a.clone(), b.clone()], 500.0);
        r.motion(600.0, |s| vec![at(a.clone(), -90.0 * s, 0.0, 0.0), at(b.clone(), 90.0 * s, 0.0, 0.0)]);
        r.hold(&[at(a.clone(), -90.0, 0.0, 0.0), at(b.clone(), 90.0, 0.0, 0.0)], 400.0);
        assert!(r.onsets(Kind::Zoom).is_empty(), "{fingers} fingers");
    }
    // One hand only.
    let mut r = Run::new();
    let a = hand(1, HOME, 1);
    r.hold(&[a.clone()], 300.0);
    r.motion(600.0, |s| vec![at(a.clone(), -90.0 * s, 0.0, 0.0)]);
    assert!(r.onsets(Kind::Zoom).is_empty());
}

#[test]
fn push_open_and_point_and_not_slow() {
    for (fingers, shape) in [(5, Shape::Open), (1, Shape::Point)] {
        let mut r = Run::new();
        let h = hand(1, HOME, fingers);
        r.hold(&[h.clone()], 500.0);
        r.motion(300.0, |s| vec![at(h.clone(), 0.0, 0.0, -150.0 * s)]);
        r.hold(&[at(h.clone(), 0.0, 0.0, -150.0)], 300.0);
        r.motion(1100.0, |s| vec![at(h.clone(), 0.0, 0.0, -150.0 * (1.0 - s))]);
        let p = r.onsets(Kind::Push);
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p[0].shape, Some(shape));
        assert!(p[0].t_ms - 500.0 <= 150.0, "latency {}", p[0].t_ms - 500.0);
        assert!(r.onsets(Kind::Swipe).is_empty());
    }
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 300.0);
    r.motion(1500.0, |s| vec![at(h.clone(), 0.0, 0.0, -150.0 * s)]);
    assert!(r.onsets(Kind::Push).is_empty(), "a slow approach is no push");
}

#[test]
fn a_push_whose_palm_lands_on_the_forearm_for_one_frame_is_a_push() {
    // Mid-push the palm centre is found 135 mm down the forearm for one frame (a far Kinect
    // hand), and is back the next. That jump is no tracker swap: the history before it
    // stands, and the push is recognised, not lost to two history resets.
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 500.0);
    let mut k = 0;
    r.motion(300.0, |s| {
        k += 1;
        let glitch = if k == 4 { (-30.0, 135.0, 20.0) } else { (0.0, 0.0, 0.0) };
        vec![at(h.clone(), glitch.0, glitch.1, glitch.2 - 150.0 * s)]
    });
    r.hold(&[at(h.clone(), 0.0, 0.0, -150.0)], 300.0);
    let p = r.onsets(Kind::Push);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(r.onsets(Kind::Swipe).is_empty(), "{:?}", r.onsets(Kind::Swipe));
}

#[test]
fn a_push_takes_its_shape_from_the_counts_it_showed_even_when_they_flicker() {
    // The hand pointed (one finger) long enough for that to be its steadied count; then the
    // tracker reports 3-5 tips, never the same count for three frames, so the steadied count
    // stays at one. The push that follows is an open-hand push all the same.
    let mut r = Run::new();
    r.hold(&[hand(1, HOME, 1)], 600.0);
    let flicker = [4, 5, 3, 5, 4, 5, 3, 4, 5, 4, 3, 5];
    let mut k = 0;
    r.motion(300.0, |_| {
        k += 1;
        vec![hand(1, HOME, flicker[k % flicker.len()])]
    });
    r.motion(300.0, |s| {
        k += 1;
        vec![at(hand(1, HOME, flicker[k % flicker.len()]), 0.0, 0.0, -150.0 * s)]
    });
    let p = r.onsets(Kind::Push);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].shape, Some(Shape::Open));
}

#[test]
fn a_fast_push_fires_on_its_first_big_step_when_the_whole_hand_moves() {
    // 12 mm, then 36 mm in one frame: that step is 75% of the approach. With the hand's
    // surface moving along it is a fast push, recognised on that very frame; with the surface
    // staying put it is the palm centre jumping, and no push.
    for (follows, pushes) in [(true, 1), (false, 0)] {
        let mut r = Run::new();
        r.depth = Some(if follows { |z| z + 15.0 } else { |_| 415.0 });
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 600.0);
        r.step(&[at(h.clone(), 0.0, 0.0, -12.0)]);
        r.step(&[at(h.clone(), 0.0, 0.0, -48.0)]);
        let p = r.onsets(Kind::Push);
        assert_eq!(p.len(), pushes, "surface follows: {follows}: {p:?}");
        if let Some(p) = p.first() {
            assert_eq!(p.t_ms, r.t - DT, "on the frame of the big step");
        }
    }
}

#[test]
fn a_push_whose_palm_centre_jitters_is_carried_by_the_hand_surface() {
    // A hand near the sensor: its palm centre's depth jumps ±18 mm from frame to frame while
    // the whole hand pushes 100 mm, so the palm's path is far longer than its approach. The
    // surface depth approaches smoothly: a push. The same palm with a surface that stays put
    // (fingers curling under a jumping palm centre) is none.
    for (moves, pushes) in [(true, 1), (false, 0)] {
        let mut r = Run::new();
        r.depth = Some(|z| z);
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 600.0);
        let jitter = [18.0, -18.0, 18.0, -18.0, 18.0, -18.0, 18.0, -18.0, 18.0];
        for (k, j) in jitter.iter().enumerate() {
            let dz = if moves { -100.0 * (k as f32 + 1.0) / jitter.len() as f32 } else { 0.0 };
            // The surface depth is the palm's without the jitter.
            r.depth = Some(if k % 2 == 0 { |z| z - 18.0 } else { |z| z + 18.0 });
            r.step(&[at(h.clone(), 0.0, 0.0, dz + j)]);
        }
        assert_eq!(r.onsets(Kind::Push).len(), pushes, "surface moves: {moves}: {:?}", r.onsets(Kind::Push));
    }
}

#[test]
fn a_palm_depth_jumping_back_and_forth_is_no_push() {
    // Scratching: the palm centre lands on the curling fingers and off again, its depth
    // jumping by 25-30 mm a frame (no single step most of the motion); over 270 ms it nets
    // 70 mm towards the sensor, but travels three times that.
    let mut r = Run::new();
    r.hold(&[hand(1, [0.0, 50.0, 400.0], 5)], 600.0);
    for z in [372.0, 396.0, 368.0, 392.0, 364.0, 388.0, 358.0, 330.0] {
        r.step(&[hand(1, [0.0, 50.0, z], 5)]);
    }
    assert!(r.onsets(Kind::Push).is_empty(), "{:?}", r.all.iter().map(|e| (e.kind, e.phase)).collect::<Vec<_>>());
}

#[test]
fn a_palm_centre_that_dips_while_the_hand_stays_is_no_push() {
    // Curling fingers cover the palm centre: its depth dips 55 mm in four frames, and the
    // palm moves little sideways, but the hand's surface as a whole stays where it was.
    // Without the surface depth that is a push; with a surface that follows the palm it is
    // one still; with a surface that stays put it is none.
    let steady: fn(f32) -> f32 = |_| 395.0;
    let follows: fn(f32) -> f32 = |z| z - 5.0;
    for (depth, pushes) in [(None, 1), (Some(follows), 1), (Some(steady), 0)] {
        let mut r = Run::new();
        r.depth = depth;
        r.hold(&[hand(1, [0.0, 50.0, 400.0], 5)], 600.0);
        for z in [396.0, 385.0, 368.0, 345.0] {
            r.step(&[hand(1, [0.0, 50.0, z], 5)]);
        }
        r.hold(&[hand(1, [0.0, 50.0, 400.0], 5)], 300.0);
        assert_eq!(r.onsets(Kind::Push).len(), pushes, "surface {:?}", depth.map(|f| f(345.0)));
    }
}

#[test]
fn lost_tips_on_a_hand_that_still_reaches_out_are_no_grasp() {
    // The tracker loses every tip of an open hand, but the hand still reaches as far as it
    // did: no fist. The same loss with the hand's extent halved is a grasp, and so is one
    // with its extent grown by a third (the tracker counted the fist's forearm as hand).
    for (extent, grasps) in [(118.0, 0), (60.0, 1), (160.0, 1)] {
        let mut r = Run::new();
        r.extent = Some(120.0);
        r.hold(&[hand(1, HOME, 5)], 600.0);
        r.extent = Some(extent);
        r.hold(&[hand(1, HOME, 0)], 400.0);
        assert_eq!(r.onsets(Kind::Grasp).len(), grasps, "extent {extent}");
    }
}

#[test]
fn grasp_from_open_to_fist_quickly_only() {
    let mut r = Run::new();
    let open = hand(1, HOME, 5);
    let mut fist = hand(1, HOME, 0);
    r.hold(&[open.clone()], 600.0);
    // Closing over 250 ms: 5, 3, 1, then none; a knuckle flickers in as a near tip.
    r.hold(&[hand(1, HOME, 3)], 100.0);
    r.hold(&[hand(1, HOME, 1)], 100.0);
    r.hold(&[fist.clone()], 100.0);
    fist.tips = vec![(0.0, 45.0)];
    r.hold(&[fist.clone()], 100.0);
    r.hold(&[hand(1, HOME, 0)], 400.0);
    assert_eq!(r.onsets(Kind::Grasp).len(), 1);
    // Slowly closing, or closing to a pointing index, is no grasp.
    let mut r = Run::new();
    r.hold(&[open.clone()], 600.0);
    r.hold(&[hand(1, HOME, 1)], 600.0);
    let mut r2 = Run::new();
    r2.hold(&[open.clone()], 600.0);
    for k in (0..5).rev() {
        r2.hold(&[hand(1, HOME, k)], 250.0);
    }
    assert!(r.onsets(Kind::Grasp).is_empty(), "open to point");
    assert!(r2.onsets(Kind::Grasp).is_empty(), "slow close");
}

#[test]
fn a_far_open_hand_whose_count_flickers_grasps_when_it_closes_at_once() {
    // A small hand far from a Kinect: its open count flickers between three and five and
    // never averages the strict 4.5. Closing at once (three fingers, then none, held) is a
    // grasp, recognised after the longer closed window. Near misses with the same open
    // hand: a curl of 150 ms (scratching), and a curl that passes through two and one.
    let flicker = [3, 5, 3, 4, 3, 5, 3, 3, 4, 5, 3, 3];
    let open = |r: &mut Run, ms: f64| {
        let mut k = 0;
        r.motion(ms, |_| {
            k += 1;
            vec![hand(1, HOME, flicker[k % flicker.len()])]
        });
    };
    let mut r = Run::new();
    open(&mut r, 900.0);
    let closed_at = r.t;
    r.hold(&[hand(1, HOME, 0)], 600.0);
    let g = r.onsets(Kind::Grasp);
    assert_eq!(g.len(), 1, "{g:?}");
    assert!(g[0].t_ms - closed_at <= 400.0, "latency {}", g[0].t_ms - closed_at);
    // With the weak open turned off, no grasp: the strict rule alone misses it.
    let mut cfg = GestureConfig::default();
    cfg.grasp.weak_closed_ms = 0.0;
    let mut r = Run::new();
    r.g = Gestures::new(cfg);
    open(&mut r, 900.0);
    r.hold(&[hand(1, HOME, 0)], 600.0);
    assert!(r.onsets(Kind::Grasp).is_empty(), "weak open off");
    let mut r = Run::new();
    for _ in 0..4 {
        open(&mut r, 600.0);
        r.hold(&[hand(1, HOME, 0)], 150.0);
    }
    open(&mut r, 600.0);
    assert!(r.onsets(Kind::Grasp).is_empty(), "scratching: {:?}", r.onsets(Kind::Grasp));
    let mut r = Run::new();
    open(&mut r, 900.0);
    r.hold(&[hand(1, HOME, 2)], 100.0);
    r.hold(&[hand(1, HOME, 1)], 100.0);
    r.hold(&[hand(1, HOME, 0)], 600.0);
    assert!(r.onsets(Kind::Grasp).is_empty(), "slow curl: {:?}", r.onsets(Kind::Grasp));
}

#[test]
fn a_hand_closing_while_its_palm_comes_nearer_is_a_grasp_not_a_push() {
    // Closing: the palm centre moves onto the fist, 50 mm nearer the sensor, within 100 ms.
    // With the fingers kept out, the same approach is an open push.
    for (closes, grasps, pushes) in [(true, 1, 0), (false, 0, 1)] {
        let mut r = Run::new();
        r.hold(&[hand(1, HOME, 5)], 600.0);
        let fingers = if closes { 0 } else { 5 };
        r.motion(100.0, |s| vec![at(hand(1, HOME, if s < 0.5 { 2 } else { fingers }), 0.0, 0.0, -50.0 * s)]);
        r.hold(&[at(hand(1, HOME, fingers), 0.0, 0.0, -50.0)], 500.0);
        assert_eq!(r.onsets(Kind::Grasp).len(), grasps, "closes {closes}");
        assert_eq!(r.onsets(Kind::Push).len(), pushes, "closes {closes}");
    }
}

#[test]
fn an_open_hand_curling_to_point_while_its_palm_comes_nearer_is_no_push() {
    // Curling four fingers moves the palm centre 50 mm nearer within 130 ms; the count goes
    // from five to one. A pose change, not a push. The pointing push that follows is one.
    let mut r = Run::new();
    r.hold(&[hand(1, HOME, 5)], 600.0);
    r.motion(130.0, |s| vec![at(hand(1, HOME, if s < 0.3 { 5 } else { 1 }), 0.0, 0.0, -50.0 * s)]);
    r.hold(&[at(hand(1, HOME, 1), 0.0, 0.0, -50.0)], 600.0);
    assert!(r.onsets(Kind::Push).is_empty(), "{:?}", r.onsets(Kind::Push));
    r.motion(300.0, |s| vec![at(hand(1, HOME, 1), 0.0, 0.0, -50.0 - 150.0 * s)]);
    r.hold(&[at(hand(1, HOME, 1), 0.0, 0.0, -200.0)], 400.0);
    let p = r.onsets(Kind::Push);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].shape, Some(Shape::Point));
}

#[test]
fn a_hand_that_loses_its_fingers_right_after_a_push_is_no_grasp() {
    // An open push up to the sensor; as it stops, the hand shows no finger (they ran off the
    // image), and the grasp would fire about 300 ms after the push. The same loss of fingers
    // with no push before it is a grasp.
    for (pushes, grasps) in [(true, 0), (false, 1)] {
        let mut r = Run::new();
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 600.0);
        let dz = if pushes { -150.0 } else { 0.0 };
        r.motion(300.0, |s| vec![at(h.clone(), 0.0, 0.0, dz * s)]);
        r.hold(&[at(h.clone(), 0.0, 0.0, dz)], 50.0);
        r.hold(&[at(hand(1, HOME, 0), 0.0, 0.0, dz)], 500.0);
        assert_eq!(r.onsets(Kind::Push).len(), pushes as usize, "pushes {pushes}");
        assert_eq!(r.onsets(Kind::Grasp).len(), grasps, "pushes {pushes}");
    }
}

#[test]
fn a_hand_split_in_two_is_no_grasp() {
    // An open hand pushed up to the sensor: the tracker splits it, a second "hand" appears
    // 40 mm away with some of its fingers, and the first shows none. The same loss of fingers
    // with no other hand near is a grasp.
    for (other, grasps) in [(true, 0), (false, 1)] {
        let mut r = Run::new();
        r.hold(&[hand(1, HOME, 5)], 600.0);
        let mut split = vec![hand(1, HOME, 0)];
        if other {
            split.push(at(hand(2, HOME, 2), 0.0, 40.0, 0.0));
        }
        r.hold(&split, 400.0);
        assert_eq!(r.onsets(Kind::Grasp).len(), grasps, "second hand {other}");
    }
}

#[test]
fn a_fist_the_tracker_sees_closed_is_a_grasp_though_its_palm_jumps() {
    // A fist pointed at the sensor: after two frames, the tracker's palm lands on the
    // forearm, 110 mm down and 40 mm deeper, and the fist's front is one tip 120 mm above
    // it; the extent is then larger than the open hand's. Only the tracker's closed view tells it is a fist, and the
    // palm's jump is no tracker swap. Without that view there is no grasp.
    for (closed, grasps) in [(Some(true), 1), (None, 0)] {
        let mut r = Run::new();
        r.extent = Some(110.0);
        r.closed = closed.map(|_| false);
        r.hold(&[hand(1, HOME, 5)], 600.0);
        r.hold(&[hand(1, HOME, 2)], 40.0);
        // Two frames of the fist centred right, then the palm on the forearm.
        r.extent = Some(60.0);
        r.closed = closed;
        r.hold(&[hand(1, HOME, 0)], 60.0);
        r.extent = Some(200.0);
        let forearm = H { tips: vec![(0.0, 120.0)], ..at(hand(1, HOME, 0), 0.0, 110.0, 40.0) };
        r.hold(&[forearm.clone()], 100.0);
        r.hold(&[at(hand(1, HOME, 0), 0.0, 20.0, 0.0)], 40.0);
        r.hold(&[forearm], 300.0);
        assert_eq!(r.onsets(Kind::Grasp).len(), grasps, "closed view {closed:?}");
    }
}

#[test]
fn a_roll_jittering_back_and_forth_is_no_rotation() {
    // A far hand's tips turn 20 degrees one way and 10 back, frame after frame: the roll nets
    // 60 degrees but travels nearly three times that.
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 400.0);
    for off in [20.0f32, 10.0, 30.0, 20.0, 40.0, 30.0, 50.0, 40.0, 60.0] {
        r.step(&[turned(h.clone(), off)]);
    }
    assert!(r.onsets(Kind::Rotate).is_empty(), "{:?}", r.onsets(Kind::Rotate));
}

#[test]
fn fingers_curling_are_no_rotation() {
    // An open hand curls three fingers: the two tips left (still tracked) sweep about the
    // palm by 25 degrees a frame before the steadied count has followed the drop.
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 400.0);
    for off in [25.0f32, 50.0] {
        r.step(&[turned(hand(1, HOME, 2), off)]);
    }
    assert!(r.onsets(Kind::Rotate).is_empty(), "{:?}", r.onsets(Kind::Rotate));
}

#[test]
fn a_push_by_a_hand_that_shows_no_finger_is_no_push() {
    // The hand was open, then its tips were lost (a fist, or fingers hidden) before it moved
    // towards the sensor: the steadied count at the window's start still says open.
    let mut r = Run::new();
    r.hold(&[hand(1, HOME, 5)], 600.0);
    r.step(&[hand(1, HOME, 0)]);
    r.step(&[hand(1, HOME, 0)]);
    r.motion(270.0, |s| vec![at(hand(1, HOME, 0), 0.0, 0.0, -80.0 * s)]);
    assert!(r.onsets(Kind::Push).is_empty(), "{:?}", r.onsets(Kind::Push));
}

#[test]
fn a_turn_one_way_then_the_other_without_a_rest_is_two_rotations() {
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 400.0);
    r.motion(700.0, |s| vec![turned(h.clone(), 70.0 * s)]);
    r.motion(1400.0, |s| vec![turned(h.clone(), 70.0 - 140.0 * s)]);
    r.hold(&[turned(h.clone(), -70.0)], 600.0);
    let e = r.onsets(Kind::Rotate);
    assert_eq!(e.iter().map(|e| e.direction).collect::<Vec<_>>(), vec![Some(Direction::Ccw), Some(Direction::Cw)], "{e:?}");
    let ends: Vec<_> = r.all.iter().filter(|e| e.kind == Kind::Rotate && e.phase == Phase::End).collect();
    assert_eq!(ends.len(), 2, "every begin has its end");
    // The second one's angle counts from where the first one turned to.
    assert!((ends[1].angle_deg.expect("angle") + 140.0).abs() < 10.0, "{:?}", ends[1]);
}

#[test]
fn rotate_cw_and_ccw_and_not_small_turns() {
    for (deg, dir) in [(70.0f32, Direction::Ccw), (-70.0, Direction::Cw)] {
        let mut r = Run::new();
        let h = hand(1, HOME, 5);
        r.hold(&[h.clone()], 400.0);
        r.motion(700.0, |s| vec![turned(h.clone(), deg * s)]);
        r.hold(&[turned(h.clone(), deg)], 600.0);
        let e = r.onsets(Kind::Rotate);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].direction, Some(dir));
        let end = r.all.iter().rev().find(|e| e.kind == Kind::Rotate && e.phase == Phase::End).expect("end");
        assert!((end.angle_deg.expect("angle") - deg).abs() < 5.0, "{end:?}");
    }
    let mut r = Run::new();
    let h = hand(1, HOME, 5);
    r.hold(&[h.clone()], 400.0);
    r.motion(700.0, |s| vec![turned(h.clone(), 20.0 * s)]);
    assert!(r.onsets(Kind::Rotate).is_empty(), "20 degrees is no rotation");
}

fn cursor_hand(id: u32, palm: [f32; 3]) -> H {
    // Thumb out to the side (80 degrees off the index), index up.
    H { id, user: 0, palm, tips: vec![(-80.0, 75.0), (0.0, 95.0)], letter: None }
}

#[test]
fn cursor_then_thumb_retracts_selects() {
    let mut r = Run::new();
    let c = cursor_hand(1, HOME);
    r.hold(&[c.clone()], 600.0);
    // The thumb retracts: its track ends, the index (track id 101) stays.
    for _ in 0..10 {
        r.frame.t_ms = r.t;
        let h = &mut r.frame.hands[0];
        h.tips.retain(|t| t.id == 101);
        h.extended = 1;
        h.palm_vel_mm_s = [0.0; 3];
        r.again();
    }
    assert_eq!(r.onsets(Kind::Cursor).len(), 1);
    let sel = r.onsets(Kind::Select);
    assert_eq!(sel.len(), 1, "{:?}", r.all.iter().map(|e| (e.kind, e.phase)).collect::<Vec<_>>());
    assert!(sel[0].position.is_some());
}

#[test]
fn a_palm_glitch_just_before_the_thumb_retracts_still_selects() {
    // One frame's palm centre jumps 50 mm (the tracker's palm landing on the wrist for a
    // frame) just before the thumb retracts. When the count settles on one finger, that
    // frame is the oldest of the steadiness window; the hand itself was steady.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 600.0);
    for k in 0..10 {
        r.frame.t_ms = r.t;
        let h = &mut r.frame.hands[0];
        h.palm_vel_mm_s = [0.0; 3];
        h.palm_mm = HOME;
        if k == 0 {
            h.palm_mm[1] += 50.0;
        } else {
            h.tips.retain(|t| t.id == 101);
            h.extended = 1;
        }
        r.again();
    }
    assert_eq!(r.onsets(Kind::Select).len(), 1, "{:?}", r.all.iter().map(|e| (e.kind, e.phase)).collect::<Vec<_>>());
}

#[test]
fn a_curled_thumb_beside_the_index_is_no_cursor_pose() {
    // The second tip lies 80 degrees off the index but only 38 mm from the palm (the index
    // 95 mm): a curled thumb's knuckle, not a thumb held out. No cursor, then no select.
    let mut r = Run::new();
    let h = H { id: 1, user: 0, palm: HOME, tips: vec![(-80.0, 38.0), (0.0, 95.0)], letter: None };
    r.hold(&[h.clone()], 600.0);
    r.hold(&[H { tips: vec![(0.0, 95.0)], ..h.clone() }], 300.0);
    assert!(r.onsets(Kind::Cursor).is_empty(), "{:?}", r.onsets(Kind::Cursor));
    assert!(r.onsets(Kind::Select).is_empty());
    // The same hand with the thumb held out makes both.
    let mut r = Run::new();
    r.hold(&[H { tips: vec![(-80.0, 70.0), (0.0, 95.0)], ..h.clone() }], 600.0);
    r.hold(&[H { tips: vec![(0.0, 95.0)], ..h }], 300.0);
    assert_eq!(r.onsets(Kind::Cursor).len(), 1);
}

#[test]
fn a_second_tip_flickering_under_the_cursor_is_no_select() {
    // A resting hand: the index is out, a knuckle beside it shows as a second tip in one
    // frame of three. The counts never settle on one, so a cursor begins and lives; when the
    // knuckle finally stays away, that is no thumb retracting.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 300.0);
    for k in 0..28 {
        r.frame.t_ms = r.t;
        let h = &mut r.frame.hands[0];
        h.palm_vel_mm_s = [0.0; 3];
        let both = k < 18 && k % 3 == 2;
        let c = cursor_hand(1, HOME);
        h.tips.clear();
        h.tips.extend(c.tips.iter().enumerate().filter(|&(j, _)| both || j == 1).map(|(j, &(a, d))| TipInput {
            id: 100 + j as u32,
            pos_mm: tip_pos(HOME, a, d),
            finger: None,
        }));
        h.extended = h.tips.len() as u8;
        r.again();
    }
    assert_eq!(r.onsets(Kind::Cursor).len(), 1, "{:?}", r.all.iter().map(|e| (e.kind, e.phase)).collect::<Vec<_>>());
    assert!(r.onsets(Kind::Select).is_empty(), "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
}

/// Frames of a cursor hand whose index (track 101) has run off the top of the image: the
/// thumb (track 100) is the one tip in view, the index counts as an unseen extended finger.
/// Every fourth frame shows a stray second tip beside the thumb (a knuckle), which is no
/// cursor shape. Then the thumb retracts: `after` extended fingers are left, none in view.
fn index_off_the_image(r: &mut Run, after: u8) {
    let thumb = |d: f32| tip_pos(HOME, -80.0, d);
    for k in 0..30 {
        r.frame.t_ms = r.t;
        let h = &mut r.frame.hands[0];
        h.palm_vel_mm_s = [0.0; 3];
        h.tips.clear();
        if k < 20 {
            h.tips.push(TipInput { id: 100, pos_mm: thumb(75.0), finger: None });
            if k % 4 == 3 {
                h.tips.push(TipInput { id: 200 + k, pos_mm: thumb(60.0).map(|c| c + 12.0), finger: None });
            }
            h.extended = h.tips.len() as u8 + 1;
        } else {
            h.extended = after;
        }
        r.again();
    }
}

#[test]
fn the_thumb_retracting_selects_with_the_index_off_the_image() {
    // A hand near the sensor, its index held up out of view: the cursor lives on the thumb
    // and the unseen index, and the thumb retracting is a select.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 600.0);
    index_off_the_image(&mut r, 1);
    assert_eq!(r.onsets(Kind::Cursor).len(), 1, "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
    assert_eq!(r.onsets(Kind::Select).len(), 1, "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
    // The whole hand closing (nothing left extended) is no select.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 600.0);
    index_off_the_image(&mut r, 0);
    assert!(r.onsets(Kind::Select).is_empty(), "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
}

#[test]
fn a_cursor_on_the_thumb_and_an_index_out_of_view() {
    // The index is never seen: it leaves the top of the image where `unseen_mm` says. The
    // thumb out to the side and the index's exit make the cursor shape, the cursor sits at
    // the exit, and the thumb retracting selects. With the thumb beside the exit (no L) there
    // is no cursor.
    let exit = [HOME[0], HOME[1] - 60.0, HOME[2] - 10.0];
    for (thumb_deg, cursors) in [(-80.0f32, 1), (-15.0, 0)] {
        let mut r = Run::new();
        for k in 0..40 {
            r.frame.t_ms = r.t;
            r.frame.hands.clear();
            let mut h = HandInput { id: 1, palm_mm: HOME, extended: 2, unseen_mm: vec![exit], ..Default::default() };
            if k < 30 {
                h.tips.push(TipInput { id: 100, pos_mm: tip_pos(HOME, thumb_deg, 75.0), finger: None });
            } else {
                h.extended = 1;
            }
            r.frame.hands.push(h);
            r.again();
        }
        let log = r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>();
        let c = r.onsets(Kind::Cursor);
        assert_eq!(c.len(), cursors, "thumb at {thumb_deg}: {log:?}");
        assert_eq!(r.onsets(Kind::Select).len(), cursors, "thumb at {thumb_deg}: {log:?}");
        if let Some(c) = c.first() {
            assert_eq!(c.position_mm, Some(exit), "the cursor sits where the index leaves the image");
        }
    }
}

#[test]
fn a_cursor_on_a_thumb_and_an_index_both_out_of_view() {
    // A hand so near the sensor that the index leaves the image at the top and the thumb at
    // the side: the two exits make the cursor shape, the cursor sits at the index's exit
    // (the higher one), and the thumb retracting (one finger left, out of view) selects. Two
    // fingers leaving the top side by side (index and middle) are no cursor.
    let index = [HOME[0], HOME[1] - 60.0, HOME[2] - 10.0];
    for (thumb, cursors) in [([HOME[0] + 70.0, HOME[1] - 10.0, HOME[2] - 10.0], 1), ([HOME[0] + 15.0, HOME[1] - 58.0, HOME[2] - 10.0], 0)] {
        let mut r = Run::new();
        for k in 0..40 {
            r.frame.t_ms = r.t;
            r.frame.hands.clear();
            // The exits in either order: the tracker does not sort them.
            let both = if k % 2 == 0 { vec![index, thumb] } else { vec![thumb, index] };
            let (extended, unseen_mm) = if k < 30 { (2, both) } else { (1, vec![index]) };
            r.frame.hands.push(HandInput { id: 1, palm_mm: HOME, extended, unseen_mm, ..Default::default() });
            r.again();
        }
        let log = r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>();
        let c = r.onsets(Kind::Cursor);
        assert_eq!(c.len(), cursors, "thumb at {thumb:?}: {log:?}");
        assert_eq!(r.onsets(Kind::Select).len(), cursors, "thumb at {thumb:?}: {log:?}");
        if let Some(c) = c.first() {
            assert_eq!(c.position_mm, Some(index), "the cursor sits where the index leaves the image");
        }
    }
}

#[test]
fn the_cursor_follows_its_index_to_a_new_track() {
    // The index is lost for a few frames and found again under a new track id; the thumb
    // then retracts, leaving the new track: a select.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 600.0);
    for k in 0..24 {
        r.frame.t_ms = r.t;
        let h = &mut r.frame.hands[0];
        h.palm_vel_mm_s = [0.0; 3];
        let c = cursor_hand(1, HOME);
        h.tips.clear();
        for (j, &(a, d)) in c.tips.iter().enumerate() {
            // 0..4: the index lost; 4..16: the index back as track 150; then the thumb gone.
            let id = match j {
                0 if k >= 16 => continue,
                0 => 100,
                _ if k < 4 => continue,
                _ => 150,
            };
            h.tips.push(TipInput { id, pos_mm: tip_pos(HOME, a, d), finger: None });
        }
        h.extended = if k < 4 { 2 } else { h.tips.len() as u8 };
        r.again();
    }
    assert_eq!(r.onsets(Kind::Cursor).len(), 1, "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
    assert_eq!(r.onsets(Kind::Select).len(), 1, "{:?}", r.all.iter().map(|e| (e.t_ms, e.kind, e.phase)).collect::<Vec<_>>());
}

#[test]
fn a_tracker_swap_under_the_cursor_is_no_select() {
    // The cursor hand's id jumps to another hand 150 mm away that shows the index alone:
    // the pose changed because the hand did, not because the thumb retracted.
    let mut r = Run::new();
    r.hold(&[cursor_hand(1, HOME)], 600.0);
    r.frame.t_ms = r.t;
    let h = &mut r.frame.hands[0];
    h.tips.retain(|t| t.id == 101);
    h.extended = 1;
    h.palm_mm[0] += 150.0;
    for t in h.tips.iter_mut() {
        t.pos_mm[0] += 150.0;
    }
    r.again();
    assert_eq!(r.onsets(Kind::Cursor).len(), 1);
    assert!(r.onsets(Kind::Select).is_empty(), "{:?}", r.all.iter().map(|e| (e.kind, e.phase)).collect::<Vec<_>>());
}

#[test]
fn a_v_sign_is_no_cursor_and_two_cursors_make_a_window() {
    let mut r = Run::new();
    let v = H { id: 1, user: 0, palm: HOME, tips: vec![(-12.0, 95.0), (12.0, 95.0)], letter: None };
    r.hold(&[v], 800.0);
    assert!(r.onsets(Kind::Cursor).is_empty());

    let mut r = Run::new();
    let (a, b) = (cursor_hand(1, [-85.0, 20.0, 600.0]), cursor_hand(2, [85.0, -20.0, 600.0]));
    r.hold(&[a.clone(), b.clone()], 600.0);
    r.motion(900.0, |s| vec![at(a.clone(), -85.0 * s, 40.0 * s, 0.0), at(b.clone(), 85.0 * s, -40.0 * s, 0.0)]);
    r.hold(&[at(a.clone(), -85.0, 40.0, 0.0), at(b.clone(), 85.0, -40.0, 0.0)], 700.0);
    // Coming back together is no new window.
    r.motion(1200.0, |s| {
        vec![at(a.clone(), -85.0 * (1.0 - s), 40.0 * (1.0 - s), 0.0), at(b.clone(), 85.0 * (1.0 - s), -40.0 * (1.0 - s), 0.0)]
    });
    r.hold(&[a.clone(), b.clone()], 500.0);
    let w = r.onsets(Kind::Window);
    assert_eq!(w.len(), 1, "{w:?}");
    let last = r.all.iter().rev().find(|e| e.kind == Kind::Window && e.rect.is_some()).expect("rect");
    let rect = last.rect.expect("rect");
    assert!(rect.w > 0.05 && rect.h > 0.0, "{rect:?}");
    assert!(r.onsets(Kind::Cursor).is_empty(), "a window's hands make no cursors");
    assert!(r.onsets(Kind::Select).is_empty());
}

#[test]
fn letters_with_hysteresis() {
    let mut r = Run::new();
    let mut h = hand(1, HOME, 0);
    h.letter = Some(('A', 0.9));
    r.hold(&[h.clone()], 150.0); // too short
    h.letter = Some(('B', 0.9));
    r.hold(&[h.clone()], 500.0);
    h.letter = Some(('B', 0.5)); // dips, but above the off threshold
    r.hold(&[h.clone()], 300.0);
    h.letter = Some(('L', 0.3)); // below: released
    r.hold(&[h.clone()], 300.0);
    let begins: Vec<_> = r.onsets(Kind::Letter).iter().map(|e| e.letter).collect();
    assert_eq!(begins, vec![Some('B')]);
    assert_eq!(r.all.iter().filter(|e| e.kind == Kind::Letter && e.phase == Phase::End).count(), 1);
}

#[test]
fn touches_go_down_move_and_up_mirrored() {
    let mut r = Run::new();
    let h = hand(1, [100.0, 0.0, 600.0], 1);
    r.step(&[h.clone()]);
    assert_eq!(r.touches.len(), 1);
    assert_eq!(r.touches[0].phase, TouchPhase::Down);
    // Camera +x is the user's left, so the screen's left half.
    assert!(r.touches[0].x < 0.5);
    r.step(&[at(h.clone(), 10.0, 0.0, 0.0)]);
    assert_eq!(r.touches[0].phase, TouchPhase::Move);
    // Gone: held within the grace time, then lifted once.
    let grace = TouchConfig::default().grace_ms;
    let mut phases = Vec::new();
    for _ in 0..((grace / DT) as usize + 3) {
        r.step(&[]);
        phases.extend(r.touches.iter().map(|t| t.phase));
    }
    assert_eq!(phases.iter().filter(|&&p| p == TouchPhase::Up).count(), 1, "{phases:?}");
    assert_eq!(phases.last(), Some(&TouchPhase::Up), "{phases:?}");
    assert!(phases.iter().take_while(|&&p| p != TouchPhase::Up).count() >= (grace / DT) as usize - 1, "{phases:?}");
    r.step(&[]);
    assert!(r.touches.is_empty());
}

/// A fingertip the tracker misses for a frame or a few comes back as the same touch: no up
/// and down between, which clients would read as a tap. Its touch carries its own velocity.
#[test]
fn a_tip_missed_for_a_few_frames_keeps_its_touch_and_its_velocity() {
    let mut r = Run::new();
    let mut phases = Vec::new();
    let mut vx = Vec::new();
    for i in 0..20 {
        // The hand moves 6 mm a frame towards camera +x (screen left, mirrored); its tip is
        // missed in frames 8 and 12-14.
        let h = at(hand(1, [0.0, 0.0, 600.0], 1), 6.0 * i as f32, 0.0, 0.0);
        let missed = i == 8 || (12..=14).contains(&i);
        r.step(&if missed { vec![] } else { vec![h] });
        phases.extend(r.touches.iter().map(|t| t.phase));
        vx.extend(r.touches.iter().filter(|t| t.phase == TouchPhase::Move).map(|t| t.vx));
    }
    assert_eq!(phases.iter().filter(|&&p| p == TouchPhase::Down).count(), 1, "{phases:?}");
    assert!(!phases.contains(&TouchPhase::Up), "{phases:?}");
    // 6 mm per 33 ms frame over a 700 mm wide box, mirrored: about -0.26 screen widths per s.
    let want = -(6.0 / (DT as f32 / 1000.0)) / 700.0;
    let steady: Vec<f32> = vx[2..].to_vec();
    assert!(steady.iter().all(|v| (v - want).abs() < 0.05), "vx {steady:?}, want {want}");
    // The hand's own velocity is not the touch's: a still hand with a moving tip.
    let mut r = Run::new();
    for i in 0..6 {
        let mut h = hand(1, [0.0, 0.0, 600.0], 1);
        h.tips[0].0 = -60.0 + 5.0 * i as f32;
        r.step(&[h]);
    }
    assert!(r.touches[0].vx.abs() > 0.01, "the tip turns about a still palm: {:?}", r.touches[0]);
}

/// A finger the tracker loses and finds again under a new id, where its held touch was,
/// carries that touch on: one down, no up, the same touch id throughout.
#[test]
fn a_tip_found_again_under_a_new_id_carries_its_touch_on() {
    let mut r = Run::new();
    let mut seen = Vec::new();
    for i in 0..20 {
        // Hand 1 (tip ids 100...) until frame 9, nothing for three frames, then the same hand
        // under a new id (tip ids 200...), moving on 3 mm a frame.
        let h = at(hand(if i < 10 { 1 } else { 2 }, [0.0, 0.0, 600.0], 1), 3.0 * i as f32, 0.0, 0.0);
        r.step(&if (10..13).contains(&i) { vec![] } else { vec![h] });
        seen.extend(r.touches.iter().map(|t| (t.id, t.phase)));
    }
    assert_eq!(seen.iter().filter(|s| s.1 == TouchPhase::Down).count(), 1, "{seen:?}");
    assert!(seen.iter().all(|s| s.1 != TouchPhase::Up && s.0 == seen[0].0), "{seen:?}");
    // A new tip farther than takeover_mm from the held touch is a touch of its own.
    let mut r = Run::new();
    let mut downs = 0;
    for i in 0..8 {
        let h = if i < 3 { hand(1, [0.0, 0.0, 600.0], 1) } else { hand(2, [120.0, 0.0, 600.0], 1) };
        r.step(&[h]);
        downs += r.touches.iter().filter(|t| t.phase == TouchPhase::Down).count();
    }
    assert_eq!(downs, 2);
}

/// A touch that has begun lives on while its tip is within the edge margin outside the box,
/// at the screen's edge; beyond it, it is lifted. A new tip in the margin is no touch.
#[test]
fn a_touch_at_the_box_edge_does_not_go_up_and_down() {
    let cfg = TouchConfig::default();
    let width = cfg.box_max_mm[0] - cfg.box_min_mm[0];
    // Palm x that puts the one tip `dx` mm beyond the box's +x side (the screen's left).
    let palm_x = |dx: f32| cfg.box_max_mm[0] + dx - tip_pos([0.0; 3], -60.0, 90.0)[0];
    let mut r = Run::new();
    let mut seen = Vec::new();
    for dx in [-30.0, -10.0, 5.0, 0.5 * cfg.edge_margin * width, -5.0, 5.0, -5.0] {
        r.step(&[hand(1, [palm_x(dx), 0.0, 600.0], 1)]);
        seen.extend(r.touches.iter().map(|t| (t.phase, t.x)));
    }
    assert_eq!(seen.iter().filter(|s| s.0 == TouchPhase::Down).count(), 1, "{seen:?}");
    assert!(seen.iter().all(|s| s.0 != TouchPhase::Up && (0.0..=1.0).contains(&s.1)), "{seen:?}");
    assert_eq!(seen[3].1, 0.0, "clamped to the screen's edge: {seen:?}");
    // Beyond the margin: held for the grace time, then lifted.
    let mut up = false;
    for _ in 0..((cfg.grace_ms / DT) as usize + 2) {
        r.step(&[hand(1, [palm_x(2.0 * cfg.edge_margin * width), 0.0, 600.0], 1)]);
        up |= r.touches.iter().any(|t| t.phase == TouchPhase::Up);
    }
    assert!(up);
    // A tip first seen in the margin starts no touch.
    let mut r = Run::new();
    r.step(&[hand(3, [palm_x(5.0), 0.0, 600.0], 1)]);
    assert!(r.touches.is_empty(), "{:?}", r.touches);
}

#[test]
fn a_hand_that_vanishes_ends_its_gestures() {
    let mut r = Run::new();
    let (a, b) = (hand(1, [-70.0, 0.0, 600.0], 1), hand(2, [70.0, 0.0, 600.0], 1));
    r.hold(&[a.clone(), b.clone()], 400.0);
    r.motion(300.0, |s| vec![at(a.clone(), -100.0 * s, 0.0, 0.0), at(b.clone(), 100.0 * s, 0.0, 0.0)]);
    assert_eq!(r.g.active_count(), 1);
    // Missing for one frame: bridged.
    r.step(&[at(a.clone(), -100.0, 0.0, 0.0)]);
    assert_eq!(r.g.active_count(), 1, "a one-frame dropout is bridged");
    // Gone for longer than the grace: the zoom ends.
    r.hold(&[at(a.clone(), -100.0, 0.0, 0.0)], 300.0);
    assert_eq!(r.g.active_count(), 0);
    assert_eq!(r.all.iter().filter(|e| e.kind == Kind::Zoom && e.phase == Phase::End).count(), 1);
}

#[test]
fn bad_config_is_refused_with_the_key() {
    let e = GestureConfig::from_toml("[swipe]\nmin_distance_mm = -3").expect_err("negative");
    assert!(e.contains("swipe.min_distance_mm"), "{e}");
    let e = GestureConfig::from_toml("[swipe]\nmin_distanse_mm = 3").expect_err("typo");
    assert!(e.contains("min_distanse_mm"), "{e}");
    assert!(GestureConfig::from_toml("[zoom]\nmin_ratio = 0.2").is_ok());
}

fn check_begin_end(all: &[GestureEvent]) -> Result<(), String> {
    let mut open: Vec<(Kind, u32)> = Vec::new();
    for e in all {
        match e.phase {
            Phase::Begin => {
                if open.contains(&(e.kind, e.id)) {
                    return Err(format!("{e:?} begun twice"));
                }
                open.push((e.kind, e.id));
            }
            Phase::Update | Phase::End => {
                let Some(k) = open.iter().position(|o| *o == (e.kind, e.id)) else { return Err(format!("{e:?} without begin")) };
                if e.phase == Phase::End {
                    open.swap_remove(k);
                }
            }
            Phase::Instant => {}
        }
    }
    if open.is_empty() {
        Ok(())
    } else {
        Err(format!("never ended: {open:?}"))
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_static_hand_emits_nothing(fingers in 0usize..6, x in -200.0f32..200.0, y in -150.0f32..150.0, z in 300.0f32..1200.0) {
        let mut r = Run::new();
        let h = hand(1, [x, y, z], fingers);
        r.hold(&[h], 3000.0);
        prop_assert!(r.all.iter().all(|e| e.kind == Kind::Cursor), "{:?}", r.all);
    }

    #[test]
    fn random_streams_never_panic_and_every_begin_ends(
        steps in proptest::collection::vec((0u32..4, -400.0f32..400.0, -300.0f32..300.0, 100.0f32..1500.0, 0usize..6, any::<bool>()), 1..200)
    ) {
        let mut r = Run::new();
        let mut hands: Vec<H> = Vec::new();
        for (id, x, y, z, n, letter) in steps {
            let mut h = hand(id, [x, y, z], n);
            h.user = id / 2;
            if letter { h.letter = Some(('A', 0.9)); }
            match hands.iter().position(|k| k.id == id) {
                Some(k) if n == 0 && x > 300.0 => { hands.remove(k); } // the hand vanishes
                Some(k) => hands[k] = h,
                None => hands.push(h),
            }
            r.step(&hands);
        }
        r.hold(&[], 300.0); // every hand leaves, for longer than the grace
        prop_assert!(r.all.iter().all(|e| e.t_ms.is_finite()));
        prop_assert_eq!(r.g.active_count(), 0);
        check_begin_end(&r.all).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn nan_input_is_ignored(v in proptest::num::f32::ANY) {
        let mut r = Run::new();
        let h = hand(1, [v, 0.0, 600.0], 3);
        r.hold(&[h], 200.0);
        prop_assert!(r.touches.iter().all(|t| t.x.is_finite() && t.y.is_finite()));
    }
}

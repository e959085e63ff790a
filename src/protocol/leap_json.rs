//! The Leap Motion service's WebSocket JSON, as LeapJS reads it (protocol versions 1 to 6):
//! the version header, the device event, then one frame per engine frame with `hands`,
//! `pointables`, `interactionBox` and, for clients that enable them, the legacy gestures
//! (`swipe`, `screenTap`, `keyTap`, `circle`) mapped from touchless's own.
//!
//! Leap's space: millimetres from the device, x to the user's right, y up, z towards the
//! user. [`LeapSpace`] places that device in the camera frame: a camera facing the user
//! (the user's right on the image's left) with the origin `origin_mm` under the hands, the
//! camera pitched by `pitch_deg` (positive when it looks down at the hands, as a sensor above
//! a screen does).
//!
//! The tracker knows no finger identities or joints yet, so a tip's `type` comes from its
//! place around the palm (thumb side first), and its joints (`carpPosition` ...
//! `dipPosition`, which LeapJS needs to make a `Finger`) are a straight finger's, placed
//! along the palm-to-tip line at the hand model's proportions. The model fit will give both.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use touchless_gestures::{Direction, GestureConfig, GestureEvent, Kind, Phase, Side};

use crate::hand::model::SEGMENT_LENGTH;
use crate::track::TrackedHand;

/// Palm centre to a finger's base joint, × hand length (the base joints' axial place,
/// about 0.45 HL from the wrist, less the palm centre's, about 0.25 HL).
const PALM_TO_BASE_HL: f32 = 0.2;

/// The versions LeapJS may ask for (`/v1.json` ... `/v6.json`).
pub const VERSIONS: std::ops::RangeInclusive<u32> = 1..=6;

/// Where Leap's device sits in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LeapSpace {
    /// The Leap origin in the camera frame (mm): below and in front of where hands are held.
    pub origin_mm: [f32; 3],
    /// The camera's pitch (degrees), positive when it looks down at the hands.
    pub pitch_deg: f32,
}

impl Default for LeapSpace {
    fn default() -> Self {
        // Hands held about 0.7 m from the camera at its height come out about 200 mm above
        // the device, where LeapJS apps expect them.
        LeapSpace { origin_mm: [0.0, 200.0, 700.0], pitch_deg: 0.0 }
    }
}

impl LeapSpace {
    /// A camera-frame vector (a direction or velocity) in Leap's axes.
    pub fn dir(&self, v: [f32; 3]) -> [f32; 3] {
        // Into a level camera's axes (a camera pitched down has its forward axis tilted
        // towards the level camera's down, +y), then Leap's.
        let (s, c) = self.pitch_deg.to_radians().sin_cos();
        let (y, z) = (c * v[1] + s * v[2], -s * v[1] + c * v[2]);
        [-v[0], -y, z]
    }

    /// A camera-frame point in Leap's space.
    pub fn point(&self, p: [f32; 3]) -> [f32; 3] {
        let o = self.origin_mm;
        self.dir([p[0] - o[0], p[1] - o[1], p[2] - o[2]])
    }
}

/// The header a client gets first.
pub fn header(version: u32) -> String {
    json!({ "version": version, "serviceVersion": concat!("touchless ", env!("CARGO_PKG_VERSION")) }).to_string()
}

/// The device event that follows it.
pub fn device_connect() -> String {
    json!({ "event": { "type": "deviceConnect", "state": true } }).to_string()
}

/// One client's encoder: it remembers when each hand was first seen and where each tip was,
/// for `timeVisible` and tip velocities, and the gestures waiting for the next frame.
#[derive(Debug, Default)]
pub struct LeapEncoder {
    first_seen: Vec<(u32, f64)>,
    last_tips: Vec<(u32, [f32; 3], f64)>,
    gestures: Vec<Value>,
}

/// Leap's finger types by their usual angle about the palm, thumb side first (degrees from
/// the hand's direction).
const FAN_DEG: [f32; 5] = [-60.0, -25.0, -5.0, 15.0, 35.0];

impl LeapEncoder {
    /// Gesture events to send with the next frame (kept only for clients that enabled
    /// gestures; the Leap service sent none to the others).
    pub fn push_gestures(&mut self, events: &[GestureEvent], hands: &[TrackedHand], space: &LeapSpace) {
        for e in events {
            if self.gestures.len() < 64 {
                if let Some(g) = leap_gesture(e, hands, space) {
                    self.gestures.push(g);
                }
            }
        }
    }

    /// One frame's JSON.
    pub fn frame(&mut self, frame: u64, t_ms: f64, fps: f64, hands: &[TrackedHand], space: &LeapSpace, gcfg: &GestureConfig) -> String {
        self.first_seen.retain(|(id, _)| hands.iter().any(|h| h.id == *id));
        let mut jh = Vec::with_capacity(hands.len());
        let mut jp = Vec::new();
        let mut tips_now = Vec::with_capacity(self.last_tips.len());
        for h in hands {
            let since = match self.first_seen.iter().find(|(id, _)| *id == h.id) {
                Some(&(_, t)) => t,
                None => {
                    self.first_seen.push((h.id, t_ms));
                    t_ms
                }
            };
            let palm = space.point(h.palm_mm);
            let tips: Vec<[f32; 3]> = h.tips.iter().map(|t| space.point(t.pos_mm)).collect();
            let direction = hand_direction(palm, &tips);
            let (types, side) = finger_types(palm, direction, &tips, h.side);
            for (k, t) in h.tips.iter().enumerate() {
                let vel = match self.last_tips.iter().find(|(id, _, _)| *id == t.id) {
                    Some(&(_, p, tp)) if t_ms > tp => {
                        let dt = ((t_ms - tp) / 1000.0) as f32;
                        [(tips[k][0] - p[0]) / dt, (tips[k][1] - p[1]) / dt, (tips[k][2] - p[2]) / dt]
                    }
                    _ => [0.0; 3],
                };
                tips_now.push((t.id, tips[k], t_ms));
                let d = unit(sub(tips[k], palm)).unwrap_or(direction);
                let [carp, mcp, pip, dip] = straight_joints(palm, tips[k], types[k]);
                let basis = bone_basis(d, space);
                jp.push(json!({
                    "carpPosition": carp, "mcpPosition": mcp, "pipPosition": pip, "dipPosition": dip, "btipPosition": tips[k],
                    "bases": [basis, basis, basis, basis],
                    "id": t.id, "handId": h.id, "type": types[k], "tool": false, "extended": true,
                    "tipPosition": tips[k], "stabilizedTipPosition": tips[k], "tipVelocity": vel,
                    "direction": d, "length": norm(sub(tips[k], palm)) - h.facts.palm_radius_mm.max(0.0),
                    "width": 18.0, "touchZone": "none", "touchDistance": 0.0,
                    "timeVisible": (t_ms - since) / 1000.0,
                }));
            }
            jh.push(hand_json(h, side, palm, direction, space, (t_ms - since) / 1000.0));
        }
        self.last_tips = tips_now;
        let center = [0, 1, 2].map(|i| 0.5 * (gcfg.touch.box_min_mm[i] + gcfg.touch.box_max_mm[i]));
        let size = [0, 1, 2].map(|i| gcfg.touch.box_max_mm[i] - gcfg.touch.box_min_mm[i]);
        let size = space.dir(size).map(f32::abs);
        let gestures = std::mem::take(&mut self.gestures);
        json!({
            "id": frame, "timestamp": (t_ms * 1000.0).round() as i64, "currentFrameRate": fps,
            "hands": jh, "pointables": jp, "gestures": gestures,
            "interactionBox": { "center": space.point(center), "size": size },
            "r": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "s": 1.0, "t": [0.0, 0.0, 0.0],
        })
        .to_string()
    }
}

/// The palm faces the screen, away from the user: towards the camera.
fn palm_normal(space: &LeapSpace) -> [f32; 3] {
    space.dir([0.0, 0.0, -1.0])
}

/// A bone's basis as Leap gives it (x across, y out of the back of the finger, z from the
/// tip back towards the wrist) for a bone pointing along `d`.
fn bone_basis(d: [f32; 3], space: &LeapSpace) -> [[f32; 3]; 3] {
    let z = [-d[0], -d[1], -d[2]];
    let n = palm_normal(space).map(|v| -v);
    let k = dot(n, z);
    let y = unit([n[0] - k * z[0], n[1] - k * z[1], n[2] - k * z[2]]).unwrap_or([0.0, 1.0, 0.0]);
    let x = [y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]];
    [x, y, z]
}

fn hand_json(h: &TrackedHand, side: Side, palm: [f32; 3], direction: [f32; 3], space: &LeapSpace, visible_s: f64) -> Value {
    let extended = h.tips.len().min(5) as f32;
    let grab = if h.facts.closed { 1.0 } else { (5.0 - extended) / 5.0 };
    let normal = palm_normal(space);
    let radius = (h.facts.extent_mm * 0.5).clamp(40.0, 120.0);
    json!({
        "id": h.id, "type": if side == Side::Left { "left" } else { "right" },
        "palmPosition": palm, "stabilizedPalmPosition": palm, "palmVelocity": space.dir(h.palm_vel_mm_s),
        "palmNormal": normal, "direction": direction,
        "sphereCenter": [palm[0], palm[1], palm[2] - 20.0], "sphereRadius": radius,
        "grabStrength": grab, "pinchStrength": 0.0, "confidence": if h.facts.partial { 0.5 } else { 1.0 },
        "timeVisible": visible_s, "palmWidth": 2.0 * h.facts.palm_radius_mm,
        "r": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "s": 1.0, "t": [0.0, 0.0, 0.0],
    })
}

/// A straight finger's joints from the palm centre to its tip: carpal (the palm centre),
/// base, middle and last joints at the hand model's segment proportions.
fn straight_joints(palm: [f32; 3], tip: [f32; 3], finger: u8) -> [[f32; 3]; 4] {
    let seg = SEGMENT_LENGTH[usize::from(finger.min(4))];
    let total = PALM_TO_BASE_HL + seg[0] + seg[1] + seg[2];
    let at = |f: f32| [palm[0] + f * (tip[0] - palm[0]), palm[1] + f * (tip[1] - palm[1]), palm[2] + f * (tip[2] - palm[2])];
    let base = PALM_TO_BASE_HL / total;
    [palm, at(base), at(base + seg[0] / total), at(base + (seg[0] + seg[1]) / total)]
}

/// Palm to fingers: the mean direction to the tips, or up when there are none.
fn hand_direction(palm: [f32; 3], tips: &[[f32; 3]]) -> [f32; 3] {
    let mut s = [0.0; 3];
    for t in tips {
        if let Some(d) = unit(sub(*t, palm)) {
            s = [s[0] + d[0], s[1] + d[1], s[2] + d[2]];
        }
    }
    unit(s).unwrap_or([0.0, 1.0, 0.0])
}

/// Each tip's finger type (0 thumb ... 4 little): the tips in order of their angle about the
/// palm, thumb side first, matched in that order to the fan of usual finger angles with the
/// least squared difference. A hand whose side is not known takes the side that fits better.
/// Returns the types and the side taken.
fn finger_types(palm: [f32; 3], direction: [f32; 3], tips: &[[f32; 3]], side: Option<Side>) -> (Vec<u8>, Side) {
    // A right hand seen from behind (palm to the screen) has its thumb on the user's left.
    match side {
        Some(Side::Left) => (fit_fan(palm, direction, tips, 1.0).1, Side::Left),
        Some(Side::Right) => (fit_fan(palm, direction, tips, -1.0).1, Side::Right),
        None => {
            let (r, l) = (fit_fan(palm, direction, tips, -1.0), fit_fan(palm, direction, tips, 1.0));
            if l.0 < r.0 {
                (l.1, Side::Left)
            } else {
                (r.1, Side::Right)
            }
        }
    }
}

/// The fan fitted with the thumb on the side `thumb_sign` gives: its cost and the types.
fn fit_fan(palm: [f32; 3], direction: [f32; 3], tips: &[[f32; 3]], thumb_sign: f32) -> (f32, Vec<u8>) {
    let across = [direction[1], -direction[0], 0.0];
    let angle = |t: &[f32; 3]| {
        let d = sub(*t, palm);
        let (a, b) = (dot(d, direction), dot(d, across) * thumb_sign);
        -b.atan2(a).to_degrees()
    };
    let mut order: Vec<usize> = (0..tips.len()).collect();
    order.sort_by(|&i, &j| angle(&tips[i]).total_cmp(&angle(&tips[j])));
    let n = tips.len().min(5);
    let mut best = (f32::INFINITY, 0u32);
    // Every increasing choice of n of the five types, as a bit mask.
    for mask in 0u32..32 {
        if mask.count_ones() as usize != n {
            continue;
        }
        let types = (0..5).filter(|b| mask & (1 << b) != 0);
        let cost: f32 = order.iter().zip(types).map(|(&i, f)| (angle(&tips[i]) - FAN_DEG[f]).powi(2)).sum();
        if cost < best.0 {
            best = (cost, mask);
        }
    }
    let mut out = vec![2u8; tips.len()];
    let types = (0..5u8).filter(|b| best.1 & (1 << b) != 0);
    for (&i, f) in order.iter().zip(types) {
        out[i] = f;
    }
    (best.0, out)
}

/// A touchless gesture as a Leap gesture, for those Leap had: a swipe is a `swipe`, a push a
/// `screenTap`, a select a `keyTap`, a rotation a `circle`.
fn leap_gesture(e: &GestureEvent, hands: &[TrackedHand], space: &LeapSpace) -> Option<Value> {
    let hand = e.hands.as_slice().first().and_then(|id| hands.iter().find(|h| h.id == *id));
    let at = e.position_mm.or(hand.map(|h| h.palm_mm)).map(|p| space.point(p)).unwrap_or([0.0, 200.0, 0.0]);
    let state = match e.phase {
        Phase::Begin => "start",
        Phase::Update => "update",
        Phase::Instant | Phase::End => "stop",
    };
    let common =
        |kind: &str| json!({ "id": e.id, "type": kind, "state": state, "handIds": e.hands.as_slice(), "pointableIds": [], "duration": 0 });
    let mut g = match e.kind {
        Kind::Swipe => {
            let d = match e.direction? {
                Direction::Left => [-1.0, 0.0, 0.0],
                Direction::Right => [1.0, 0.0, 0.0],
                Direction::Up => [0.0, 1.0, 0.0],
                Direction::Down => [0.0, -1.0, 0.0],
                _ => return None,
            };
            let speed = hand.map(|h| norm(h.palm_vel_mm_s)).unwrap_or(0.0);
            let mut g = common("swipe");
            g["startPosition"] = json!(at);
            g["position"] = json!(at);
            g["direction"] = json!(d);
            g["speed"] = json!(speed);
            g
        }
        Kind::Push | Kind::Select => {
            let mut g = common(if e.kind == Kind::Push { "screenTap" } else { "keyTap" });
            g["position"] = json!(at);
            g["direction"] = json!(if e.kind == Kind::Push { [0.0, 0.0, -1.0] } else { [0.0, -1.0, 0.0] });
            g["progress"] = json!(1.0);
            g
        }
        Kind::Rotate => {
            let a = e.angle_deg.unwrap_or(0.0);
            let mut g = common("circle");
            g["center"] = json!(at);
            // Counter-clockwise as the user sees it turns about +z (towards the user).
            g["normal"] = json!([0.0, 0.0, if a >= 0.0 { 1.0 } else { -1.0 }]);
            g["progress"] = json!(a.abs() / 360.0);
            g["radius"] = json!(hand.map(|h| (h.facts.extent_mm * 0.5).clamp(40.0, 120.0)).unwrap_or(60.0));
            g
        }
        _ => return None,
    };
    g["duration"] = json!(0);
    Some(g)
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}
fn unit(a: [f32; 3]) -> Option<[f32; 3]> {
    let n = norm(a);
    (n.is_finite() && n > 1e-6).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackedTip;

    fn hand(side: Option<Side>, tip_offsets: &[[f32; 2]]) -> TrackedHand {
        let palm = [0.0, 0.0, 700.0];
        let tips = tip_offsets
            .iter()
            .enumerate()
            .map(|(k, o)| TrackedTip {
                id: 10 + k as u32,
                pos_mm: [palm[0] + o[0], palm[1] + o[1], palm[2] - 10.0],
                px: [0.0; 2],
                blind: 0,
            })
            .collect();
        TrackedHand { id: 1, palm_mm: palm, tips, side, ..TrackedHand::default() }
    }

    #[test]
    fn the_camera_frame_maps_to_leaps_axes() {
        let s = LeapSpace::default();
        // At the origin's height and depth, on the image's left (camera -x) = the user's right.
        assert_eq!(s.point([-100.0, 200.0, 700.0]), [100.0, 0.0, 0.0]);
        // Up in the image (camera -y) is Leap +y; farther from the camera is towards the user.
        assert_eq!(s.point([0.0, 0.0, 750.0]), [0.0, 200.0, 50.0]);
        // Pitched down 90 degrees, the camera's forward axis is Leap's down.
        let p = LeapSpace { origin_mm: [0.0; 3], pitch_deg: 90.0 }.dir([0.0, 0.0, 1.0]);
        assert!((p[1] + 1.0).abs() < 1e-6 && p[2].abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn an_open_right_hand_has_five_fingers_thumb_first_on_the_users_left() {
        // Camera +x is the user's left; a right hand's thumb sticks out that way.
        let fan: Vec<[f32; 2]> =
            [-60.0f32, -25.0, -5.0, 15.0, 35.0].iter().map(|a| [-(a.to_radians().sin()) * 90.0, -(a.to_radians().cos()) * 90.0]).collect();
        let h = hand(Some(Side::Right), &fan);
        let mut enc = LeapEncoder::default();
        let v: Value =
            serde_json::from_str(&enc.frame(7, 1000.0, 30.0, &[h], &LeapSpace::default(), &GestureConfig::default())).expect("json");
        assert_eq!(v["id"], 7);
        assert_eq!(v["timestamp"], 1_000_000);
        let types: Vec<u64> = v["pointables"].as_array().expect("pointables").iter().map(|p| p["type"].as_u64().expect("type")).collect();
        assert_eq!(types, [0, 1, 2, 3, 4]);
        let thumb = v["pointables"].as_array().expect("p").iter().find(|p| p["type"] == 0).expect("thumb");
        assert!(thumb["tipPosition"][0].as_f64().expect("x") < 0.0, "the thumb is on the user's left: {thumb}");
        assert!(v["hands"][0]["direction"][1].as_f64().expect("y") > 0.9, "fingers up: {}", v["hands"][0]["direction"]);
        // One tip held straight up is not a thumb.
        let v: Value = serde_json::from_str(&enc.frame(
            8,
            1033.0,
            30.0,
            &[hand(None, &[[0.0, -90.0]])],
            &LeapSpace::default(),
            &GestureConfig::default(),
        ))
        .expect("json");
        assert_ne!(v["pointables"][0]["type"], 0);
        assert!(v["hands"][0]["grabStrength"].as_f64().expect("grab") > 0.5);
    }
}

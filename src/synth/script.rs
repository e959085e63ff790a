//! Scripts: keyframed hand motion with the gesture intervals it performs.
//!
//! A script is TOML (or JSON) of this shape (docs/synth-scripts.md has the full text):
//!
//! ```toml
//! name = "my-swipe"
//! duration_ms = 2000
//! fps = 30
//! [[users]]            # optional; one user at x = 0 by default
//! x_mm = 0
//! [[hands]]
//! id = 0
//! side = "right"
//! user = 0
//! keys = [
//!   { t_ms = 0,    pos = [-110, 0, 0], shape = "open" },
//!   { t_ms = 800,  pos = [-110, 0, 0], shape = "open" },
//!   { t_ms = 1080, pos = [110, 0, 0],  shape = "open", rot = [0, 0, 0] },
//! ]
//! [[gestures]]
//! kind = "swipe"
//! direction = "left"
//! hands = [0]
//! start_ms = 800
//! end_ms = 1080
//! ```
//!
//! `pos` is the wrist in millimetres relative to the user's hand home, a point
//! `REACH_MM` in front of the body (camera axes: x right in the image, y down, z away
//! from the camera). `rot` is (roll, pitch, yaw) in degrees from palm-towards-camera,
//! fingers up; + roll turns the fingers towards image +x. Between keys the hand moves on a
//! smooth-step profile; it exists from its first key to its last, except between two keys
//! marked `hidden = true`.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::depth::{GestureLabel, Side};
use crate::hand::pose::orientation_from_degrees;
use crate::hand::{named_shape, HandPose, HandShape};

/// How far in front of the body the hands' home is.
pub const REACH_MM: f32 = 380.0;
/// The home's height below the camera axis (the wrist sits below the image centre so the
/// whole hand is in view).
pub const HOME_Y_MM: f32 = 60.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Script {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub duration_ms: f64,
    #[serde(default = "default_fps")]
    pub fps: f64,
    #[serde(default)]
    pub users: Vec<User>,
    pub hands: Vec<HandTrack>,
    /// `None`: the script makes no claim about gestures (no `gestures.json` is written).
    /// `Some([])`: it performs none, so any gesture event is a false positive.
    #[serde(default)]
    pub gestures: Option<Vec<GestureLabel>>,
    #[serde(default)]
    pub scene: SceneOptions,
    /// Objects in the room: capsules (spheres where `a` = `b`) in the camera frame.
    #[serde(default)]
    pub props: Vec<Prop>,
}

/// A prop: a capsule in the camera frame (mm), drawn as background (label 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prop {
    pub a: [f32; 3],
    pub b: [f32; 3],
    pub radius: f32,
}

fn default_fps() -> f64 {
    30.0
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SceneOptions {
    /// A wall this far behind the body (mm); 0 for none.
    pub wall_behind_mm: f32,
    /// A table at this height below the camera axis (mm), in front of the body; 0 for none.
    pub table_below_mm: f32,
    /// Draw the users' bodies.
    pub body: bool,
    /// Added to every user's body depth (mm); randomised variants set it.
    pub body_offset_mm: f32,
    /// Radius of the smooth union joining each hand's capsules into one surface (mm); 0
    /// draws separate capsules.
    pub blend_mm: f32,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions { wall_behind_mm: 900.0, table_below_mm: 0.0, body: true, body_offset_mm: 0.0, blend_mm: 0.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct User {
    /// Lateral offset of the body (camera x, mm).
    pub x_mm: f32,
    /// Body depth (mm); the sensor model's default when absent.
    pub depth_mm: Option<f32>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandTrack {
    pub id: u32,
    pub side: Side,
    #[serde(default)]
    pub user: usize,
    #[serde(default)]
    pub shape: HandShape,
    /// Amplitude of natural tremor and drift added to the wrist (mm).
    #[serde(default = "default_jitter")]
    pub jitter_mm: f32,
    /// This hand's own way of making every shape: degrees added to each joint angle of
    /// every key (as `HandPose::fingers`), within the joints' limits.
    #[serde(default)]
    pub style_deg: [[f32; 4]; 5],
    pub keys: Vec<Key>,
}

fn default_jitter() -> f32 {
    1.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Key {
    pub t_ms: f64,
    pub pos: [f32; 3],
    #[serde(default)]
    pub rot: [f32; 3],
    pub shape: String,
    #[serde(default)]
    pub hidden: bool,
    /// Forearm pitch (degrees, + towards the back of the hand).
    #[serde(default = "default_forearm")]
    pub forearm_pitch: f32,
}

fn default_forearm() -> f32 {
    40.0
}

impl Key {
    pub fn new(t_ms: f64, pos: [f32; 3], rot: [f32; 3], shape: &str) -> Self {
        Key { t_ms, pos, rot, shape: shape.into(), hidden: false, forearm_pitch: default_forearm() }
    }
}

/// A script checked and resolved: shapes looked up, keys sorted.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub script: Script,
    hands: Vec<ResolvedHand>,
}

#[derive(Debug, Clone)]
struct ResolvedHand {
    keys: Vec<ResolvedKey>,
    phase: [f32; 6],
}

#[derive(Debug, Clone)]
struct ResolvedKey {
    t_ms: f64,
    pos: Vector3<f32>,
    orientation: UnitQuaternion<f32>,
    /// The orientation without the letter's own turn: the forearm's reference.
    base: UnitQuaternion<f32>,
    angles: [[f32; 4]; 5],
    letter: Option<char>,
    hidden: bool,
    forearm_pitch: f32,
}

/// The state of one hand at a moment.
#[derive(Debug, Clone, Copy)]
pub struct HandAt {
    pub pose: HandPose,
    /// The letter shown, when the hand holds a letter shape steady.
    pub letter: Option<char>,
}

fn smoothstep(x: f64) -> f32 {
    let x = x.clamp(0.0, 1.0);
    (x * x * (3.0 - 2.0 * x)) as f32
}

impl Script {
    /// Parse TOML, or JSON when the text starts with `{`.
    pub fn parse(text: &str) -> Result<Script, String> {
        if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| e.to_string())
        } else {
            toml::from_str(text).map_err(|e| e.to_string())
        }
    }

    pub fn frames(&self) -> usize {
        (self.duration_ms * self.fps / 1000.0).floor().max(1.0) as usize
    }

    /// Check and resolve.
    pub fn resolve(self) -> Result<Resolved, String> {
        if !(self.duration_ms.is_finite() && self.duration_ms > 0.0) {
            return Err(format!("duration_ms {} must be positive", self.duration_ms));
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(format!("fps {} must be in (0, 1000]", self.fps));
        }
        if self.hands.len() > 4 {
            return Err(format!("{} hands: the renderer takes at most 4", self.hands.len()));
        }
        let users = self.users.len().max(1);
        let mut hands = Vec::new();
        for (hi, h) in self.hands.iter().enumerate() {
            h.shape.validate().map_err(|e| format!("hand {}: {e}", h.id))?;
            if h.user >= users {
                return Err(format!("hand {} belongs to user {} but the script has {users} users", h.id, h.user));
            }
            if h.keys.is_empty() {
                return Err(format!("hand {} has no keys", h.id));
            }
            let mut keys = Vec::new();
            for (ki, k) in h.keys.iter().enumerate() {
                let s = named_shape(&k.shape).ok_or_else(|| format!("hand {} key {ki}: unknown shape {:?}", h.id, k.shape))?;
                if ki > 0 && k.t_ms < h.keys[ki - 1].t_ms {
                    return Err(format!("hand {} key {ki}: t_ms {} goes back in time", h.id, k.t_ms));
                }
                let [r, p, y] = k.rot;
                let e = s.extra_rot_deg;
                // The letter's turn is in the hand's own frame, whose x a left hand mirrors: its
                // roll (about z) and yaw (about y) change sign, its pitch (about x) does not.
                let m = if h.side == Side::Left { -1.0 } else { 1.0 };
                let extra = UnitQuaternion::from_euler_angles(-e[1].to_radians(), m * e[2].to_radians(), -m * e[0].to_radians());
                keys.push(ResolvedKey {
                    t_ms: k.t_ms,
                    pos: Vector3::from(k.pos),
                    orientation: orientation_from_degrees(r, p, y) * extra,
                    base: orientation_from_degrees(r, p, y),
                    angles: styled(s.angles(), &h.style_deg),
                    letter: (k.shape.len() == 1).then(|| k.shape.chars().next()).flatten(),
                    hidden: k.hidden,
                    forearm_pitch: k.forearm_pitch.to_radians(),
                });
            }
            let mut rng = rand_pcg::Pcg32::seed_from_u64(0x5eed ^ (hi as u64 * 7919) ^ h.id as u64);
            let phase = std::array::from_fn(|_| rng.random_range(0.0..std::f32::consts::TAU));
            hands.push(ResolvedHand { keys, phase });
        }
        for g in self.gestures.iter().flatten() {
            g.validate()?;
        }
        for (i, p) in self.props.iter().enumerate() {
            if !(p.radius.is_finite() && p.radius > 0.0 && p.a.iter().chain(&p.b).all(|x| x.is_finite())) {
                return Err(format!("prop {i}: needs finite ends and a positive radius"));
            }
        }
        Ok(Resolved { script: self, hands })
    }

    /// A randomised variant: hand proportions, speed, position, roll and noise drawn from
    /// `seed`. `hand_scale` fixes the overall scale instead of drawing it; a user's two
    /// hands spread apart with it.
    pub fn randomised(&self, seed: u64, hand_scale: Option<f32>) -> (Script, Variation) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0xa11ce);
        let v = Variation {
            hand_scale: hand_scale.unwrap_or_else(|| rng.random_range(0.85..1.15)),
            time_scale: rng.random_range(0.85..1.2),
            offset_mm: [rng.random_range(-40.0..40.0), rng.random_range(-30.0..30.0), rng.random_range(-60.0..60.0)],
            roll_deg: rng.random_range(-8.0..8.0),
            noise_scale: rng.random_range(0.8..1.3),
            body_depth_offset_mm: rng.random_range(-80.0..80.0),
        };
        let mut s = self.clone();
        s.duration_ms *= v.time_scale as f64;
        // A bigger person holds their two hands further apart: each user's hands spread about
        // their keys' mean (across and up) in proportion to the hand, so that hands a script
        // keeps apart stay apart however large they are drawn. (One hand alone moves as
        // written.)
        for u in 0..s.users.len().max(1) {
            let mine = || s.hands.iter().filter(move |h| h.user == u);
            if mine().count() < 2 {
                continue;
            }
            let (mut sum, mut n) = ([0.0f64; 2], 0usize);
            for k in mine().flat_map(|h| &h.keys) {
                sum[0] += k.pos[0] as f64;
                sum[1] += k.pos[1] as f64;
                n += 1;
            }
            let mean = [(sum[0] / n as f64) as f32, (sum[1] / n as f64) as f32];
            for k in s.hands.iter_mut().filter(|h| h.user == u).flat_map(|h| &mut h.keys) {
                for a in 0..2 {
                    k.pos[a] = mean[a] + (k.pos[a] - mean[a]) * v.hand_scale;
                }
            }
        }
        for h in &mut s.hands {
            h.shape.scale = v.hand_scale;
            for f in 0..5 {
                h.shape.finger_length[f] = rng.random_range(0.94..1.06);
                h.shape.finger_width[f] = rng.random_range(0.92..1.08);
            }
            for k in &mut h.keys {
                k.t_ms *= v.time_scale as f64;
                for a in 0..3 {
                    k.pos[a] += v.offset_mm[a];
                }
                k.rot[0] += v.roll_deg;
            }
        }
        for g in s.gestures.iter_mut().flatten() {
            g.start_ms *= v.time_scale as f64;
            g.end_ms *= v.time_scale as f64;
        }
        s.scene.body_offset_mm += v.body_depth_offset_mm;
        (s, v)
    }
}

/// What a randomised variant changed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Variation {
    pub hand_scale: f32,
    pub time_scale: f32,
    pub offset_mm: [f32; 3],
    pub roll_deg: f32,
    pub noise_scale: f32,
    pub body_depth_offset_mm: f32,
}

impl Resolved {
    /// Hand `h` at `t_ms`, relative to its user's home; `None` when it is not in the scene.
    pub fn hand_at(&self, h: usize, t_ms: f64) -> Option<HandAt> {
        let hand = self.hands.get(h)?;
        let track = self.script.hands.get(h)?;
        let keys = &hand.keys;
        let first = keys.first()?;
        let last = keys.last()?;
        if t_ms < first.t_ms || t_ms > last.t_ms {
            return None;
        }
        let n = keys.partition_point(|k| k.t_ms <= t_ms);
        let (a, b) = (&keys[n.saturating_sub(1)], &keys[n.min(keys.len() - 1)]);
        if a.hidden && b.hidden {
            return None;
        }
        let span = b.t_ms - a.t_ms;
        let s = if span > 0.0 { smoothstep((t_ms - a.t_ms) / span) } else { 0.0 };
        let mut pose =
            HandPose { wrist_mm: a.pos.lerp(&b.pos, s), orientation: a.orientation.slerp(&b.orientation, s), ..HandPose::default() };
        for f in 0..5 {
            for k in 0..4 {
                pose.fingers[f][k] = a.angles[f][k] + (b.angles[f][k] - a.angles[f][k]) * s;
            }
        }
        pose.forearm_pitch = a.forearm_pitch + (b.forearm_pitch - a.forearm_pitch) * s;
        let base = a.base.slerp(&b.base, s);
        (pose.forearm_pitch, pose.forearm_yaw) = forearm_following(base, pose.orientation, pose.forearm_pitch, track.side);
        // Tremor (a few Hz) and slow drift.
        let t = (t_ms / 1000.0) as f32;
        let p = hand.phase;
        let j = track.jitter_mm;
        let tau = std::f32::consts::TAU;
        pose.wrist_mm += Vector3::new(
            j * ((tau * 3.1 * t + p[0]).sin() * 0.5 + (tau * 0.23 * t + p[3]).sin() * 2.0),
            j * ((tau * 2.3 * t + p[1]).sin() * 0.5 + (tau * 0.17 * t + p[4]).sin() * 2.0),
            j * ((tau * 1.7 * t + p[2]).sin() * 0.5 + (tau * 0.11 * t + p[5]).sin() * 2.0),
        );
        pose.clamp_to_limits();
        let letter = match (a.letter, b.letter) {
            (Some(x), Some(y)) if x == y => Some(x),
            (Some(x), _) if s == 0.0 => Some(x),
            _ => None,
        };
        Some(HandAt { pose, letter })
    }
}

/// `angles` with a hand's style added (`hand_at` keeps the pose within the joints' limits).
fn styled(mut angles: [[f32; 4]; 5], style_deg: &[[f32; 4]; 5]) -> [[f32; 4]; 5] {
    for (row, style) in angles.iter_mut().zip(style_deg) {
        for (a, d) in row.iter_mut().zip(style) {
            *a += d.to_radians();
        }
    }
    angles
}

/// Of a letter's turn of the hand (`full` against `base`), the forearm follows this share;
/// the wrist's flexion and deviation take the rest, so a hand turned to point sideways or
/// down still has its forearm coming from below, as a signer's does.
const FOREARM_FOLLOWS: f32 = 0.35;

/// The forearm's pitch and yaw in the hand's frame (see `HandPose`) that keep it where the
/// hand's `base` orientation with `pitch` puts it, turned by `FOREARM_FOLLOWS` of the way
/// to `full`; within the wrist's range.
fn forearm_following(base: UnitQuaternion<f32>, full: UnitQuaternion<f32>, pitch: f32, side: Side) -> (f32, f32) {
    if base.angle_to(&full) < 1e-4 {
        return (pitch, 0.0);
    }
    let m = if side == Side::Left { -1.0 } else { 1.0 };
    let mirror = |v: Vector3<f32>| Vector3::new(m * v.x, v.y, v.z);
    let local = Vector3::new(0.0, -pitch.cos(), -pitch.sin());
    let cam = base.slerp(&full, FOREARM_FOLLOWS) * mirror(local);
    let d = mirror(full.inverse() * cam);
    let yaw = (-d.x).clamp(-1.0, 1.0).asin();
    let p = (-d.z).atan2(-d.y);
    (p.clamp(-60f32.to_radians(), 120f32.to_radians()), yaw.clamp(-40f32.to_radians(), 40f32.to_radians()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
name = "t"
duration_ms = 1000
[[hands]]
id = 3
side = "left"
keys = [ { t_ms = 0, pos = [0, 0, 0], shape = "open" }, { t_ms = 1000, pos = [100, 0, 0], shape = "V" } ]
[[gestures]]
kind = "swipe"
direction = "left"
hands = [3]
start_ms = 0
end_ms = 1000
"#;

    #[test]
    fn parses_toml_and_interpolates_smoothly() {
        let s = Script::parse(TEXT).expect("parse");
        assert_eq!(s.frames(), 30);
        let mut r = s.resolve().expect("resolve");
        r.script.hands[0].jitter_mm = 0.0;
        let mid = r.hand_at(0, 500.0).expect("present");
        assert!((mid.pose.wrist_mm.x - 50.0).abs() < 1e-3);
        let q = r.hand_at(0, 250.0).expect("present");
        assert!(q.pose.wrist_mm.x < 25.0, "smooth-step starts slowly");
        assert!(r.hand_at(0, 1001.0).is_none());
        assert_eq!(r.hand_at(0, 1000.0).and_then(|h| h.letter), Some('V'));
        assert_eq!(mid.letter, None);
    }

    #[test]
    fn bad_scripts_are_refused_with_reasons() {
        let bad = TEXT.replace("\"V\"", "\"wave\"");
        let e = Script::parse(&bad).expect("parse").resolve().expect_err("shape");
        assert!(e.contains("unknown shape") && e.contains("wave"), "{e}");
        let bad = TEXT.replace("direction = \"left\"", "direction = \"sideways\"");
        assert!(Script::parse(&bad).expect("parse").resolve().is_err());
        assert!(Script::parse("name = 3").is_err());
    }

    fn letter_geometry(letter: char, side: Side) -> crate::hand::HandGeometry {
        let key = |t| Key::new(t, [0.0, 0.0, 0.0], [0.0; 3], &letter.to_string());
        let track = HandTrack {
            id: 0,
            side,
            user: 0,
            shape: HandShape::default(),
            jitter_mm: 0.0,
            style_deg: Default::default(),
            keys: vec![key(0.0), key(100.0)],
        };
        let script = Script {
            name: "t".into(),
            description: String::new(),
            duration_ms: 100.0,
            fps: 30.0,
            users: Vec::new(),
            hands: vec![track],
            gestures: None,
            scene: SceneOptions::default(),
            props: Vec::new(),
        };
        let mut pose = script.resolve().expect("resolve").hand_at(0, 50.0).expect("present").pose;
        pose.wrist_mm = Vector3::new(0.0, 0.0, 600.0);
        pose.geometry(&HandShape::default(), side)
    }

    /// A left hand's letter is the right hand's seen in a mirror: G and H point the other
    /// way, and every letter's joints mirror across the wrist.
    #[test]
    fn left_hand_letters_mirror_the_right_hands() {
        for c in crate::hand::LETTERS {
            let (r, l) = (letter_geometry(c, Side::Right), letter_geometry(c, Side::Left));
            for (a, b) in r.joints.iter().zip(&l.joints) {
                assert!((a.x + b.x).abs() < 0.5 && (a.y - b.y).abs() < 0.5 && (a.z - b.z).abs() < 0.5, "{c}: {a:?} vs {b:?}");
            }
        }
    }

    /// Letters that turn the whole hand keep the forearm coming up from below, as a signer's
    /// does: the elbow lies lower in the image than the wrist.
    #[test]
    fn turned_letters_keep_the_forearm_below_the_hand() {
        for c in ['G', 'H', 'P', 'Q', 'C', 'O'] {
            for side in [Side::Right, Side::Left] {
                let g = letter_geometry(c, side);
                let down = g.elbow.y - g.joints[0].y;
                assert!(down > 0.4 * HandShape::default().forearm_length_mm(), "{c} {side:?}: elbow {down:.0} mm below the wrist");
            }
        }
    }

    /// A hand's style turns every key's joints by its degrees.
    #[test]
    fn a_hands_style_turns_every_shape() {
        let s = Script::parse(TEXT).expect("parse");
        let mut styled = s.clone();
        styled.hands[0].style_deg[1] = [5.0, 3.0, -2.0, 0.0];
        let (a, b) = (s.resolve().expect("resolve"), styled.resolve().expect("resolve"));
        for t in [0.0, 1000.0] {
            let (p, q) = (a.hand_at(0, t).expect("present").pose, b.hand_at(0, t).expect("present").pose);
            let d: Vec<f32> = (0..4).map(|k| (q.fingers[1][k] - p.fingers[1][k]).to_degrees()).collect();
            assert!((d[0] - 5.0).abs() < 1e-3 && (d[1] - 3.0).abs() < 1e-3, "{d:?}");
            assert_eq!(p.fingers[2], q.fingers[2]);
        }
    }

    #[test]
    fn randomised_variants_differ_by_seed_and_repeat() {
        let s = Script::parse(TEXT).expect("parse");
        let (a, va) = s.randomised(1, None);
        let (b, _) = s.randomised(1, None);
        let (c, vc) = s.randomised(2, Some(0.8));
        assert_eq!(a, b);
        assert_ne!(va, vc);
        assert_eq!(c.hands[0].shape.scale, 0.8);
        assert!((a.gestures.as_ref().expect("g")[0].end_ms - 1000.0 * va.time_scale as f64).abs() < 1e-6);
    }
}

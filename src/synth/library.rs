//! The built-in scripts. Each is built in code for a sensor, so that the motion fits its
//! field of view (hands sit `REACH_MM` in front of the body at the sensor's body depth).
//!
//! | name | what it covers | gestures.json |
//! |---|---|---|
//! | `swipe` | one hand swipes left, right, up, down, with slow returns | 4 swipes |
//! | `swipe-two-hands` | both hands swipe left and right together | 2 swipes |
//! | `zoom` | two hands, one finger each, apart (in) and together (out), twice | 4 zooms |
//! | `push` | open-hand and index pushes towards the sensor | 4 pushes |
//! | `select` | thumb-and-index cursor moves, thumb retracts to click | 3 selects |
//! | `grasp` | open hand closes to a fist quickly | 3 grasps |
//! | `window` | two thumb-and-index hands span a selection window | 2 windows |
//! | `rotate` | open hand rotates in the image plane, cw and ccw | 4 rotates |
//! | `letters` | the 24 static ASL letters, each held ~0.9 s | 24 letters |
//! | `vocabulary` | every gesture kind in turn, one user | all kinds |
//! | `counting` | one to five fingers with global rotations (roll, pitch, yaw) | not labelled (its rolls are rotations) |
//! | `two-hands` | both hands counting side by side, crossing depth | not labelled (the same) |
//! | `two-users` | two users, four hands, counting and swiping (best with `kinect`) | 2 swipes |
//! | `fast` | rapid circles and figure-eights at up to ~2 m/s | not labelled |
//! | `edge` | a hand sliding out over the image's left, right and top edges | none |
//! | `idle` | resting, drifting, scratching, counting without gesturing | none |
//! | `demo` | two users performing the whole vocabulary, for `touchless serve` | all kinds |

use super::script::{HandTrack, Key, SceneOptions, Script, User, HOME_Y_MM, REACH_MM};
use super::sensor::SensorModel;
use crate::depth::{GestureLabel, Side};
use crate::hand::{HandShape, LETTERS};

/// Names and one-line descriptions, in the order `synth --list` prints them.
pub const BUILTIN: [(&str, &str); 17] = [
    ("swipe", "one hand swipes left, right, up and down"),
    ("swipe-two-hands", "both hands swipe left and right together"),
    ("zoom", "two hands with one finger each move apart (in) and together (out)"),
    ("push", "open-hand and index pushes towards the sensor"),
    ("select", "thumb-and-index cursor moves, thumb retracts to select"),
    ("grasp", "open hand closes to a fist quickly"),
    ("window", "two thumb-and-index hands span a selection window"),
    ("rotate", "open hand rotates in the image plane, cw and ccw"),
    ("letters", "the 24 static ASL fingerspelling letters, each held steady"),
    ("vocabulary", "every gesture kind in turn by one user"),
    ("counting", "counting one to five with global rotations (not gesture-labelled)"),
    ("two-hands", "both hands counting side by side (not gesture-labelled)"),
    ("two-users", "two users, four hands, counting and swiping (use --sensor kinect)"),
    ("fast", "rapid circles and figure-eights, not gesture-labelled"),
    ("edge", "a hand sliding out over the image edges"),
    ("idle", "resting, drifting, scratching, counting without gesturing"),
    ("demo", "two users performing the whole gesture vocabulary"),
];

/// The least distance between two users' homes (mm): shoulder to shoulder, with room for
/// the inner hands' gestures between them.
const USERS_APART_MM: f32 = 560.0;
/// Room in the view beyond a user's home for the outer hand (mm).
const OUTER_ROOM_MM: f32 = 200.0;

const RIGHT: u32 = 0;
const LEFT: u32 = 1;

/// Keys for one hand, appended in time order.
struct HandKeys {
    id: u32,
    side: Side,
    user: usize,
    keys: Vec<Key>,
}

impl HandKeys {
    fn last(&self) -> Option<&Key> {
        self.keys.last()
    }
    /// Move (or appear) to this state at `t`. A hand that `hide` took out of the scene
    /// stays out until `t` (a hidden copy of its last key there), rather than gliding to
    /// the new state, visible, all the while it was meant to be away.
    fn at(&mut self, t: f64, pos: [f32; 3], rot: [f32; 3], shape: &str) {
        if let Some(k) = self.last().filter(|k| k.hidden && k.t_ms < t).cloned() {
            self.keys.push(Key { t_ms: t, ..k });
        }
        self.keys.push(Key::new(t, pos, rot, shape));
    }
    /// Stay in the current state until `t`.
    fn hold(&mut self, t: f64) {
        if let Some(k) = self.last().cloned() {
            self.keys.push(Key { t_ms: t, ..k });
        }
    }
    /// Change only the shape, reaching it at `t`.
    fn shape(&mut self, t: f64, shape: &str) {
        if let Some(k) = self.last().cloned() {
            self.keys.push(Key { t_ms: t, shape: shape.into(), ..k });
        }
    }
    fn to(&mut self, t: f64, pos: [f32; 3]) {
        if let Some(k) = self.last().cloned() {
            self.keys.push(Key { t_ms: t, pos, ..k });
        }
    }
    fn rot(&mut self, t: f64, rot: [f32; 3]) {
        if let Some(k) = self.last().cloned() {
            self.keys.push(Key { t_ms: t, rot, ..k });
        }
    }
    /// Leave the scene after the last key and until the next `at`.
    fn hide(&mut self) {
        if let Some(k) = self.keys.last_mut() {
            k.hidden = true;
        }
    }
}

struct Builder {
    name: &'static str,
    hands: Vec<HandKeys>,
    users: Vec<User>,
    gestures: Vec<GestureLabel>,
    /// Half the image width and height in mm at the hands' home depth.
    half: (f32, f32),
    /// The users' default body depth and the furthest the sensor reads (mm).
    body_mm: f32,
    far_mm: f32,
}

impl Builder {
    fn new(name: &'static str, sensor: &SensorModel) -> Self {
        let z = sensor.body_depth_mm - REACH_MM;
        let k = sensor.intrinsics;
        let half = ((sensor.width as f64 / 2.0 / k.fx) as f32 * z, (sensor.height as f64 / 2.0 / k.fy) as f32 * z);
        Builder {
            name,
            hands: Vec::new(),
            users: vec![User::default()],
            gestures: Vec::new(),
            half,
            body_mm: sensor.body_depth_mm,
            far_mm: sensor.range_mm.1,
        }
    }
    /// Two users side by side, their homes `USERS_APART_MM` apart at least (half the view
    /// apart where that is wider), so that neither's hands reach into the other's. Where the
    /// view at arm's reach is too narrow to hold both (the time-of-flight model's 56 cm),
    /// they stand further back, as two people sharing a narrow camera would, within the
    /// sensor's range.
    fn two_users(&mut self) {
        let dx = (0.5 * self.half.0).max(0.5 * USERS_APART_MM);
        let need = dx + OUTER_ROOM_MM;
        let depth = (self.half.0 < need).then(|| {
            let hands_z = (self.body_mm - REACH_MM) * need / self.half.0;
            (hands_z + REACH_MM).min(self.far_mm - 20.0)
        });
        self.users = vec![User { x_mm: -dx, depth_mm: depth }, User { x_mm: dx, depth_mm: depth }];
    }
    fn hand(&mut self, id: u32, side: Side, user: usize) -> usize {
        if let Some(i) = self.hands.iter().position(|h| h.id == id) {
            return i;
        }
        self.hands.push(HandKeys { id, side, user, keys: Vec::new() });
        self.hands.len() - 1
    }
    fn h(&mut self, id: u32) -> &mut HandKeys {
        let side = if id % 2 == 0 { Side::Right } else { Side::Left };
        let user = (id / 2) as usize;
        let i = self.hand(id, side, user);
        &mut self.hands[i]
    }
    fn label(&mut self, kind: &str, extra: (&str, &str), hands: &[u32], start: f64, end: f64) {
        let mut g = GestureLabel {
            kind: kind.into(),
            direction: None,
            shape: None,
            letter: None,
            hands: hands.to_vec(),
            start_ms: start,
            end_ms: end,
        };
        match extra.0 {
            "direction" => g.direction = Some(extra.1.into()),
            "shape" => g.shape = Some(extra.1.into()),
            "letter" => g.letter = Some(extra.1.into()),
            _ => {}
        }
        self.gestures.push(g);
    }
    fn finish(self, description: &str, gestures: Option<bool>, end: f64) -> Script {
        let hands = self
            .hands
            .into_iter()
            .map(|h| HandTrack {
                id: h.id,
                side: h.side,
                user: h.user,
                shape: HandShape::default(),
                jitter_mm: 1.0,
                style_deg: Default::default(),
                keys: h.keys,
            })
            .collect();
        Script {
            name: self.name.into(),
            description: description.into(),
            duration_ms: end,
            fps: 30.0,
            users: self.users,
            hands,
            gestures: gestures.map(|labelled| if labelled { self.gestures } else { Vec::new() }),
            scene: SceneOptions::default(),
            props: Vec::new(),
        }
    }
}

const Z: [f32; 3] = [0.0; 3];

/// The hand ids of user `u`: right = 2u, left = 2u + 1.
fn ids(u: usize) -> (u32, u32) {
    (RIGHT + 2 * u as u32, LEFT + 2 * u as u32)
}

fn swipes(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, _) = ids(u);
    let y = 0.0;
    let mut t = t;
    b.h(r).at(t, [x0, y, 0.0], Z, "open");
    // (direction, start, end) in wrist offsets; fast strokes, slow returns.
    let strokes: [(&str, [f32; 3], [f32; 3]); 4] = [
        ("left", [x0 - 110.0, y, 0.0], [x0 + 110.0, y, 0.0]),
        ("right", [x0 + 110.0, y, 0.0], [x0 - 110.0, y, 0.0]),
        ("up", [x0, y + 70.0, 0.0], [x0, y - 70.0, 0.0]),
        ("down", [x0, y - 70.0, 0.0], [x0, y + 70.0, 0.0]),
    ];
    for (dir, from, to) in strokes {
        let h = b.h(r);
        h.to(t + 900.0, from);
        h.hold(t + 1300.0);
        let dur = if dir == "left" || dir == "right" { 280.0 } else { 230.0 };
        h.to(t + 1300.0 + dur, to);
        h.hold(t + 1700.0 + dur);
        b.label("swipe", ("direction", dir), &[r], t + 1300.0, t + 1300.0 + dur);
        t += 1700.0 + dur;
    }
    b.h(r).to(t + 900.0, [x0, y, 0.0]);
    t + 1200.0
}

fn zooms(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, l) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0 - 70.0, 0.0, 0.0], [-10.0, 0.0, 0.0], "point");
    b.h(l).at(t, [x0 + 70.0, 0.0, 0.0], [10.0, 0.0, 0.0], "point");
    for _ in 0..2 {
        b.h(r).hold(t + 700.0);
        b.h(l).hold(t + 700.0);
        b.h(r).to(t + 1300.0, [x0 - 160.0, 0.0, 0.0]);
        b.h(l).to(t + 1300.0, [x0 + 160.0, 0.0, 0.0]);
        b.label("zoom", ("direction", "in"), &[r, l], t + 700.0, t + 1300.0);
        b.h(r).hold(t + 1900.0);
        b.h(l).hold(t + 1900.0);
        b.h(r).to(t + 2500.0, [x0 - 70.0, 0.0, 0.0]);
        b.h(l).to(t + 2500.0, [x0 + 70.0, 0.0, 0.0]);
        b.label("zoom", ("direction", "out"), &[r, l], t + 1900.0, t + 2500.0);
        t += 2500.0;
    }
    b.h(r).hold(t + 600.0);
    b.h(l).hold(t + 600.0);
    b.h(l).hide();
    t + 600.0
}

fn pushes(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, _) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0, 0.0, 0.0], Z, "open");
    for shape in ["open", "point", "open", "point"] {
        let h = b.h(r);
        h.shape(t + 500.0, shape);
        h.hold(t + 900.0);
        h.to(t + 1200.0, [x0, 0.0, -150.0]);
        h.hold(t + 1500.0);
        h.to(t + 2600.0, [x0, 0.0, 0.0]);
        b.label("push", ("shape", shape), &[r], t + 900.0, t + 1200.0);
        t += 2600.0;
    }
    t + 300.0
}

fn selects(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, _) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0, 0.0, 0.0], Z, "cursor");
    for target in [[x0 + 60.0, -20.0, 0.0], [x0 - 60.0, 20.0, 0.0], [x0, -30.0, 0.0]] {
        let h = b.h(r);
        h.to(t + 1200.0, target);
        h.hold(t + 1600.0);
        h.shape(t + 1800.0, "point");
        h.hold(t + 2200.0);
        h.shape(t + 2600.0, "cursor");
        b.label("select", ("", ""), &[r], t + 1600.0, t + 1800.0);
        t += 2600.0;
    }
    t + 400.0
}

fn grasps(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, _) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0, 0.0, 0.0], Z, "open");
    for _ in 0..3 {
        let h = b.h(r);
        h.hold(t + 900.0);
        h.shape(t + 1150.0, "fist");
        h.hold(t + 1700.0);
        h.shape(t + 2700.0, "open");
        b.label("grasp", ("", ""), &[r], t + 900.0, t + 1150.0);
        t += 2700.0;
    }
    t + 300.0
}

fn windows(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, l) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0 - 100.0, 20.0, 0.0], [-15.0, 0.0, 0.0], "cursor");
    b.h(l).at(t, [x0 + 100.0, -20.0, 0.0], [15.0, 0.0, 0.0], "cursor");
    for (dx, dy) in [(170.0, 60.0), (150.0, -50.0)] {
        b.h(r).hold(t + 800.0);
        b.h(l).hold(t + 800.0);
        b.h(r).to(t + 1700.0, [x0 - dx, dy, 0.0]);
        b.h(l).to(t + 1700.0, [x0 + dx, -dy, 0.0]);
        b.label("window", ("", ""), &[r, l], t + 800.0, t + 1700.0);
        b.h(r).hold(t + 2400.0);
        b.h(l).hold(t + 2400.0);
        b.h(r).to(t + 3600.0, [x0 - 100.0, 20.0, 0.0]);
        b.h(l).to(t + 3600.0, [x0 + 100.0, -20.0, 0.0]);
        t += 3600.0;
    }
    b.h(r).hold(t + 400.0);
    b.h(l).hold(t + 400.0);
    b.h(l).hide();
    t + 400.0
}

fn rotates(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let (r, _) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0, 0.0, 0.0], Z, "open");
    // Image roll + turns the fingers towards image +x, the user's left: counter-clockwise
    // as the user sees it.
    for (dir, from, to) in [("cw", 0.0, -70.0), ("ccw", -70.0, 0.0), ("ccw", 0.0, 70.0), ("cw", 70.0, 0.0)] {
        let h = b.h(r);
        h.rot(t + 700.0, [from, 0.0, 0.0]);
        h.rot(t + 1400.0, [to, 0.0, 0.0]);
        b.label("rotate", ("direction", dir), &[r], t + 700.0, t + 1400.0);
        t += 1400.0;
    }
    b.h(r).hold(t + 600.0);
    t + 600.0
}

fn letters(b: &mut Builder, u: usize, x0: f32, t: f64, only: Option<&[char]>) -> f64 {
    let (r, _) = ids(u);
    let mut t = t;
    b.h(r).at(t, [x0, 0.0, 0.0], Z, "relaxed");
    for &c in only.unwrap_or(&LETTERS) {
        let s = c.to_string();
        let h = b.h(r);
        h.shape(t + 350.0, &s);
        h.hold(t + 1250.0);
        b.label("letter", ("letter", &s), &[r], t + 350.0, t + 1250.0);
        t += 1250.0;
    }
    b.h(r).shape(t + 400.0, "relaxed");
    t + 600.0
}

fn counting(b: &mut Builder, id: u32, x0: f32, t: f64, rots: &[[f32; 3]]) -> f64 {
    let mut t = t;
    let names = ["one", "two", "three", "four", "five"];
    let side = if id % 2 == 0 { 1.0 } else { -1.0 };
    // A hand already counting goes on from its current shape: snapping from five fingers to
    // a fist would be an (unlabelled) grasp.
    if b.h(id).last().is_some() {
        b.h(id).hold(t);
    } else {
        b.h(id).at(t, [x0, 0.0, 0.0], Z, "fist");
    }
    for (k, rot) in rots.iter().enumerate() {
        let h = b.h(id);
        h.shape(t + 300.0, names[k % 5]);
        h.rot(t + 900.0, [rot[0] * side, rot[1], rot[2] * side]);
        h.hold(t + 1300.0);
        t += 1300.0;
    }
    t
}

const COUNT_ROTS: [[f32; 3]; 10] = [
    [0.0, 0.0, 0.0],
    [-25.0, 0.0, 0.0],
    [25.0, 10.0, 0.0],
    [0.0, -20.0, 30.0],
    [-35.0, 0.0, -25.0],
    [10.0, 25.0, 0.0],
    [0.0, 0.0, 40.0],
    [40.0, -10.0, 0.0],
    [-15.0, 15.0, -35.0],
    [0.0, 0.0, 0.0],
];

/// The whole vocabulary by user `u` from `t`; returns the end time.
fn vocabulary(b: &mut Builder, u: usize, x0: f32, t: f64) -> f64 {
    let mut t = swipes(b, u, x0, t);
    t = zooms(b, u, x0, t);
    t = pushes(b, u, x0, t);
    t = selects(b, u, x0, t);
    t = grasps(b, u, x0, t);
    t = windows(b, u, x0, t);
    t = rotates(b, u, x0, t);
    letters(b, u, x0, t, Some(&['A', 'B', 'L', 'V', 'Y']))
}

/// Build the built-in script `name` for `sensor`.
pub fn builtin(name: &str, sensor: &SensorModel) -> Option<Script> {
    let (_, desc) = BUILTIN.iter().find(|(n, _)| *n == name)?;
    let name: &'static str = BUILTIN.iter().find(|(n, _)| *n == name)?.0;
    let mut b = Builder::new(name, sensor);
    let s = match name {
        "swipe" => {
            let end = swipes(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "swipe-two-hands" => {
            let (r, l) = ids(0);
            b.h(r).at(0.0, [-115.0, 0.0, 0.0], Z, "open");
            b.h(l).at(0.0, [115.0, 0.0, 0.0], Z, "open");
            let mut t = 0.0;
            for (dir, dx) in [("left", 1.0), ("right", -1.0)] {
                for (id, x) in [(r, -115.0), (l, 115.0)] {
                    let h = b.h(id);
                    h.to(t + 900.0, [x - dx * 70.0, 0.0, 0.0]);
                    h.hold(t + 1300.0);
                    h.to(t + 1600.0, [x + dx * 70.0, 0.0, 0.0]);
                    h.hold(t + 2000.0);
                    h.to(t + 3000.0, [x, 0.0, 0.0]);
                }
                b.label("swipe", ("direction", dir), &[r, l], t + 1300.0, t + 1600.0);
                t += 3000.0;
            }
            b.finish(desc, Some(true), t + 300.0)
        }
        "zoom" => {
            let end = zooms(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "push" => {
            let end = pushes(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "select" => {
            let end = selects(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "grasp" => {
            let end = grasps(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "window" => {
            let end = windows(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "rotate" => {
            let end = rotates(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "letters" => {
            let end = letters(&mut b, 0, 0.0, 0.0, None);
            b.finish(desc, Some(true), end)
        }
        "vocabulary" => {
            let end = vocabulary(&mut b, 0, 0.0, 0.0);
            b.finish(desc, Some(true), end)
        }
        "counting" => {
            let end = counting(&mut b, RIGHT, 0.0, 0.0, &COUNT_ROTS);
            let end = counting(&mut b, RIGHT, 0.0, end, &COUNT_ROTS[3..]);
            // Its roll changes of up to 55 degrees with an open hand are rotations, so it
            // makes no claim about gestures.
            b.finish(desc, None, end)
        }
        "two-hands" => {
            let e1 = counting(&mut b, RIGHT, -110.0, 0.0, &COUNT_ROTS[..8]);
            let e2 = counting(&mut b, LEFT, 110.0, 650.0, &COUNT_ROTS[2..]);
            let end = e1.max(e2);
            b.h(RIGHT).hold(end);
            b.h(LEFT).hold(end);
            b.finish(desc, None, end)
        }
        "two-users" => {
            b.two_users();
            let mut end: f64 = 0.0;
            for u in 0..2 {
                let (r, l) = ids(u);
                let x = 0.0; // positions are relative to the user's home
                let t0 = 400.0 * u as f64;
                end = end.max(counting(&mut b, r, x - 100.0, t0, &COUNT_ROTS[..6]));
                end = end.max(counting(&mut b, l, x + 100.0, t0 + 300.0, &COUNT_ROTS[4..]));
            }
            // Then user 0 swipes left with the right hand, user 1 swipes right.
            for (u, dir, s) in [(0usize, "left", 1.0f32), (1, "right", -1.0)] {
                let (r, l) = ids(u);
                let x = 0.0;
                // The other hand makes way for the stroke, which sweeps across its side.
                b.h(l).hold(end);
                b.h(l).to(end + 400.0, [x + 170.0, 0.0, 0.0]);
                b.h(l).hold(end + 2500.0);
                let h = b.h(r);
                h.hold(end);
                h.shape(end + 400.0, "open");
                h.to(end + 900.0, [x - 100.0 - s * 90.0, 0.0, 0.0]);
                h.hold(end + 1300.0);
                h.to(end + 1600.0, [x - 100.0 + s * 90.0, 0.0, 0.0]);
                h.hold(end + 2500.0);
                b.label("swipe", ("direction", dir), &[r], end + 1300.0, end + 1600.0);
            }
            b.finish(desc, Some(true), end + 2500.0)
        }
        "fast" => {
            let h = b.h(RIGHT);
            let names = ["five", "two", "one", "three", "four"];
            let mut t = 0.0;
            h.at(0.0, [0.0, 0.0, 0.0], Z, "five");
            // Circles of 90 mm radius at ~1.3 rev/s, then a figure-eight; keys every 60 ms.
            for k in 0..120 {
                let a = k as f32 * 0.5;
                let (x, y) = if k < 60 { (90.0 * a.cos(), 70.0 * a.sin()) } else { (100.0 * a.sin(), 60.0 * (2.0 * a).sin()) };
                t = 60.0 * (k + 1) as f64;
                h.at(t, [x, y, 25.0 * (0.7 * a).sin()], [10.0 * a.sin(), 0.0, 0.0], names[(k / 20) % 5]);
            }
            b.finish(desc, None, t)
        }
        "edge" => {
            let (hx, hy) = b.half;
            let h = b.h(RIGHT);
            h.at(0.0, Z, Z, "open");
            h.to(1500.0, [hx - 20.0, 0.0, 0.0]);
            h.hold(2500.0);
            h.to(4000.0, [-(hx - 20.0), 0.0, 0.0]);
            h.hold(5000.0);
            h.to(6500.0, [0.0, -(hy - HOME_Y_MM) + 60.0, 0.0]);
            h.shape(7000.0, "three");
            h.hold(8000.0);
            h.to(9500.0, [hx - 50.0, 40.0, 0.0]);
            h.hold(10500.0);
            b.finish(desc, Some(false), 10500.0)
        }
        "idle" => {
            let h = b.h(RIGHT);
            h.at(0.0, [-40.0, 40.0, 40.0], [-10.0, 20.0, 0.0], "relaxed");
            // Slow drift.
            h.to(3000.0, [20.0, 10.0, 20.0]);
            h.to(6000.0, [-30.0, 50.0, 50.0]);
            // Scratching: small fast flexing with little wrist motion.
            let mut t = 6000.0;
            for k in 0..12 {
                t += 150.0;
                h.shape(t, if k % 2 == 0 { "C" } else { "relaxed" });
            }
            // Counting slowly without gesturing.
            for s in ["one", "two", "three", "four", "five", "relaxed"] {
                h.shape(t + 500.0, s);
                h.hold(t + 1300.0);
                t += 1300.0;
            }
            h.to(t + 2500.0, [0.0, 30.0, 30.0]);
            t += 2500.0;
            let end = t;
            let l = b.h(LEFT);
            l.at(1000.0, [170.0, 60.0, 60.0], [15.0, 25.0, 0.0], "relaxed");
            l.to(5000.0, [150.0, 40.0, 40.0]);
            l.shape(8000.0, "fist");
            l.to(end, [180.0, 70.0, 70.0]);
            b.finish(desc, Some(false), end)
        }
        "demo" => {
            b.two_users();
            let e0 = vocabulary(&mut b, 0, 0.0, 0.0);
            let e1 = vocabulary(&mut b, 1, 0.0, 3000.0);
            b.finish(desc, Some(true), e0.max(e1))
        }
        _ => return None,
    };
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::sensor::SensorKind;

    #[test]
    fn every_builtin_resolves_and_labels_valid_gestures() {
        let sensor = SensorModel::new(SensorKind::Tof);
        for (name, _) in BUILTIN {
            let s = builtin(name, &sensor).expect(name);
            assert!(s.frames() > 30, "{name}");
            let g = s.gestures.clone();
            s.resolve().unwrap_or_else(|e| panic!("{name}: {e}"));
            for label in g.iter().flatten() {
                assert!(label.validate().is_ok(), "{name}: {label:?}");
            }
        }
        let kinds: std::collections::HashSet<String> =
            builtin("vocabulary", &sensor).and_then(|s| s.gestures).expect("g").into_iter().map(|g| g.kind).collect();
        assert_eq!(kinds.len(), 8, "the vocabulary covers every kind: {kinds:?}");
        assert!(builtin("nope", &sensor).is_none());
    }

    /// The vocabulary's left hand leaves after the zooms and comes back for the windows:
    /// hidden in between, not gliding across the right hand's pushes, selects and grasps.
    #[test]
    fn a_hidden_hand_stays_out_until_it_is_placed_again() {
        let sensor = SensorModel::new(SensorKind::Tof);
        let s = builtin("vocabulary", &sensor).expect("vocabulary");
        let label = |kind: &str| s.gestures.iter().flatten().filter(|g| g.kind == kind).map(|g| (g.start_ms, g.end_ms)).collect::<Vec<_>>();
        let (zoom_end, window_start) = (label("zoom").last().expect("zoom").1, label("window")[0].0);
        let left = s.hands.iter().position(|h| h.id == LEFT).expect("left hand");
        let r = s.clone().resolve().expect("resolves");
        for (start, end) in label("select").into_iter().chain(label("grasp")) {
            assert!(start > zoom_end && end < window_start);
            assert!(r.hand_at(left, 0.5 * (start + end)).is_none(), "the left hand is in the scene at {start} ms");
        }
        assert!(r.hand_at(left, zoom_end).is_some() && r.hand_at(left, window_start).is_some());
    }
}

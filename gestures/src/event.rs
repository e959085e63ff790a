//! What the gesture layer emits: gesture events and touch points.

use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

/// The gesture kinds: the spec's table, plus `cursor`, the continuous pointer of the
/// cursor-and-select gesture (its click is the `select` event).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Swipe,
    Zoom,
    Push,
    Cursor,
    Select,
    Grasp,
    Window,
    Rotate,
    Letter,
}

impl Kind {
    pub const ALL: [Kind; 9] =
        [Kind::Swipe, Kind::Zoom, Kind::Push, Kind::Cursor, Kind::Select, Kind::Grasp, Kind::Window, Kind::Rotate, Kind::Letter];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Swipe => "swipe",
            Kind::Zoom => "zoom",
            Kind::Push => "push",
            Kind::Cursor => "cursor",
            Kind::Select => "select",
            Kind::Grasp => "grasp",
            Kind::Window => "window",
            Kind::Rotate => "rotate",
            Kind::Letter => "letter",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Instant,
    Begin,
    Update,
    End,
}

/// Directions are the user's, who faces the sensor: `left` is the user's left (+x in the
/// camera frame), `up` is -y; `in` is a zoom with the hands moving apart; `cw`/`ccw` as the
/// user sees the rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Left,
    Right,
    Up,
    Down,
    In,
    Out,
    Cw,
    Ccw,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Left => "left",
            Direction::Right => "right",
            Direction::Up => "up",
            Direction::Down => "down",
            Direction::In => "in",
            Direction::Out => "out",
            Direction::Cw => "cw",
            Direction::Ccw => "ccw",
        }
    }
    pub fn opposite(self) -> Direction {
        match self {
            Direction::Left => Direction::Right,
            Direction::Right => Direction::Left,
            Direction::Up => Direction::Down,
            Direction::Down => Direction::Up,
            Direction::In => Direction::Out,
            Direction::Out => Direction::In,
            Direction::Cw => Direction::Ccw,
            Direction::Ccw => Direction::Cw,
        }
    }
}

/// The hand shape of a push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Open,
    Point,
}

impl Shape {
    pub fn name(self) -> &'static str {
        match self {
            Shape::Open => "open",
            Shape::Point => "point",
        }
    }
}

/// A rectangle in normalised screen coordinates (0..1, origin top left, mirrored so that
/// the user's left is the screen's left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

/// One or two hand ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hands {
    ids: [u32; 2],
    len: u8,
}

impl Hands {
    pub fn one(a: u32) -> Self {
        Hands { ids: [a, 0], len: 1 }
    }
    pub fn two(a: u32, b: u32) -> Self {
        Hands { ids: [a, b], len: 2 }
    }
    pub fn as_slice(&self) -> &[u32] {
        &self.ids[..self.len as usize]
    }
    pub fn contains(&self, id: u32) -> bool {
        self.as_slice().contains(&id)
    }
}

impl Serialize for Hands {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.as_slice())
    }
}

/// A gesture event. The continuous phases of one gesture share its `id`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GestureEvent {
    pub kind: Kind,
    pub phase: Phase,
    /// Instance id: `begin`, `update` and `end` of one gesture carry the same id.
    pub id: u32,
    pub user: u32,
    pub hands: Hands,
    pub t_ms: f64,
    pub direction: Option<Direction>,
    pub shape: Option<Shape>,
    /// Zoom: current hand distance over the distance at the start.
    pub scale: Option<f32>,
    /// Window: the spanned rectangle.
    pub rect: Option<Rect>,
    /// Rotate: degrees turned since the start, positive counter-clockwise as the user sees it.
    pub angle_deg: Option<f32>,
    /// Cursor, select, push: the point in normalised screen coordinates.
    pub position: Option<[f32; 2]>,
    /// The same point in millimetres, camera frame.
    pub position_mm: Option<[f32; 3]>,
    pub letter: Option<char>,
    pub confidence: Option<f32>,
}

impl GestureEvent {
    pub fn new(kind: Kind, phase: Phase, id: u32, user: u32, hands: Hands, t_ms: f64) -> Self {
        GestureEvent {
            kind,
            phase,
            id,
            user,
            hands,
            t_ms,
            direction: None,
            shape: None,
            scale: None,
            rect: None,
            angle_deg: None,
            position: None,
            position_mm: None,
            letter: None,
            confidence: None,
        }
    }
    /// `instant` or `begin`: the moment a gesture is recognised (what scoring counts).
    pub fn is_onset(&self) -> bool {
        matches!(self.phase, Phase::Instant | Phase::Begin)
    }
}

fn r3(v: f32) -> f64 {
    (v as f64 * 1000.0).round() / 1000.0
}

impl Serialize for GestureEvent {
    /// The spec's event object: `kind`, `phase`, the kind's own field, `hands`, then extras;
    /// absent fields are left out. The time is the frame's, so it is not repeated.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("kind", &self.kind)?;
        m.serialize_entry("phase", &self.phase)?;
        if let Some(d) = self.direction {
            m.serialize_entry("direction", &d)?;
        }
        if let Some(v) = self.shape {
            m.serialize_entry("shape", &v)?;
        }
        if let Some(v) = self.letter {
            m.serialize_entry("letter", &v)?;
        }
        m.serialize_entry("hands", &self.hands)?;
        m.serialize_entry("user", &self.user)?;
        m.serialize_entry("gesture_id", &self.id)?;
        if let Some(v) = self.scale {
            m.serialize_entry("scale", &r3(v))?;
        }
        if let Some(r) = self.rect {
            m.serialize_entry("rect", &[r3(r.x), r3(r.y), r3(r.w), r3(r.h)])?;
        }
        if let Some(v) = self.angle_deg {
            m.serialize_entry("angle", &r3(v))?;
        }
        if let Some(p) = self.position {
            m.serialize_entry("position", &p.map(r3))?;
        }
        if let Some(p) = self.position_mm {
            m.serialize_entry("position_mm", &p.map(|v| (v as f64 * 10.0).round() / 10.0))?;
        }
        if let Some(v) = self.confidence {
            m.serialize_entry("confidence", &r3(v))?;
        }
        m.end()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TouchPhase {
    Down,
    Move,
    Up,
}

/// A fingertip as a touch point, mapped to the screen through the interaction box. Read
/// back from JSON too: a node serves another node's touches over TUIO.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Touch {
    /// The fingertip's track id.
    pub id: u32,
    pub hand: u32,
    pub user: u32,
    pub phase: TouchPhase,
    /// Normalised screen coordinates, 0..1, origin top left, mirrored.
    pub x: f32,
    pub y: f32,
    /// Depth inside the box, 0 at its near face, 1 at its far face.
    pub z: f32,
    pub pos_mm: [f32; 3],
    /// The touch's own velocity in those units per second (x, y, z).
    pub vx: f32,
    pub vy: f32,
    pub vz: f32,
    /// Its acceleration: how fast that velocity changes (units per second²).
    pub accel: f32,
}

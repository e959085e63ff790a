//! `touchless-track/1`: one JSON object per frame (spec section 2). Serialised straight
//! from the tracker's output, without building intermediate values.

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use crate::track::{TrackedFrame, TrackedHand, TrackedTip};

pub const FORMAT: &str = "touchless-track/1";

/// One output line: borrow a tracked frame and serialise it.
pub struct TrackLine<'a> {
    pub frame: usize,
    pub t_ms: f64,
    pub tracked: &'a TrackedFrame,
    /// The gesture events emitted while processing the frame.
    pub events: &'a [touchless_gestures::GestureEvent],
}

struct Hand<'a>(&'a TrackedHand);
struct Tip<'a>(&'a TrackedTip);

fn round2(v: f32) -> f64 {
    (v as f64 * 100.0).round() / 100.0
}

impl Serialize for TrackLine<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry("frame", &self.frame)?;
        m.serialize_entry("t_ms", &self.t_ms)?;
        m.serialize_entry("hands", &Seq(self.tracked.hands().iter().map(Hand)))?;
        m.serialize_entry("events", self.events)?;
        m.end()
    }
}

/// Serialise an iterator as a sequence, once.
struct Seq<I>(I);
impl<I: Iterator<Item = T> + Clone, T: Serialize> Serialize for Seq<I> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.clone())
    }
}

impl Serialize for Hand<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let h = self.0;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("id", &h.id)?;
        m.serialize_entry("side", &h.side)?;
        m.serialize_entry("user", &h.user)?;
        m.serialize_entry("palm", &h.palm_mm.map(round2))?;
        m.serialize_entry("tips", &Seq(h.tips.iter().map(Tip)))?;
        m.serialize_entry("joints", &None::<()>)?;
        m.serialize_entry("letter", &h.letter.map(|l| l.letter))?;
        if let Some(l) = h.letter {
            m.serialize_entry("letter_confidence", &round2(l.confidence))?;
        }
        m.end()
    }
}

impl Serialize for Tip<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let t = self.0;
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry("id", &t.id)?;
        m.serialize_entry("finger", &None::<&str>)?;
        m.serialize_entry("pos", &t.pos_mm.map(round2))?;
        m.serialize_entry("px", &t.px.map(round2))?;
        m.end()
    }
}

/// Reading `touchless-track/1` back (for scoring files written by any tracker).
pub mod read {
    use serde::Deserialize;

    #[derive(Debug, Clone, Deserialize)]
    pub struct Line {
        pub frame: u64,
        pub t_ms: f64,
        pub hands: Vec<Hand>,
        #[serde(default)]
        pub events: Vec<serde_json::Value>,
    }

    #[derive(Debug, Clone, Deserialize)]
    pub struct Hand {
        pub id: u32,
        #[serde(default)]
        pub side: Option<String>,
        pub palm: Option<[f64; 3]>,
        #[serde(default)]
        pub tips: Vec<Tip>,
        #[serde(default)]
        pub joints: Option<Vec<[f64; 3]>>,
        #[serde(default)]
        pub letter: Option<String>,
    }

    #[derive(Debug, Clone, Deserialize)]
    pub struct Tip {
        pub id: u32,
        #[serde(default)]
        pub finger: Option<String>,
        pub pos: [f64; 3],
        pub px: [f64; 2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_the_spec_shape_and_reads_back() {
        let tf = TrackedFrame::default();
        let line = serde_json::to_string(&TrackLine { frame: 3, t_ms: 100.0, tracked: &tf, events: &[] }).expect("json");
        assert_eq!(line, r#"{"frame":3,"t_ms":100.0,"hands":[],"events":[]}"#);
        use touchless_gestures::{Direction, GestureEvent, Hands, Kind, Phase};
        let mut e = GestureEvent::new(Kind::Swipe, Phase::Instant, 9, 0, Hands::one(3), 100.0);
        e.direction = Some(Direction::Left);
        let line = serde_json::to_string(&TrackLine { frame: 3, t_ms: 100.0, tracked: &tf, events: &[e] }).expect("json");
        assert_eq!(
            line,
            r#"{"frame":3,"t_ms":100.0,"hands":[],"events":[{"kind":"swipe","phase":"instant","direction":"left","hands":[3],"user":0,"gesture_id":9}]}"#
        );
        let parsed: read::Line = serde_json::from_str(r#"{"frame": 12, "t_ms": 400.0, "hands": [{"id": 3, "side": "right", "palm": [1, 2, 3], "tips": [{"id": 7, "finger": "index", "pos": [1, 2, 3], "px": [4, 5]}], "joints": null, "letter": null}], "events": [{"kind": "swipe", "phase": "instant", "direction": "left", "hands": [3]}]}"#).expect("spec example");
        assert_eq!(parsed.hands[0].tips[0].id, 7);
        assert_eq!(parsed.events.len(), 1);
    }
}

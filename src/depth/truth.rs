//! Ground truth (`truth.jsonl`) and gesture labels (`gestures.json`), as the spec's
//! section 1 defines them. Unknown truth is `null` and stays `None` here.

use serde::{Deserialize, Serialize};

/// Which hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

/// One line of `truth.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTruth {
    pub frame: u64,
    pub t_ms: f64,
    pub hands: Vec<HandTruth>,
}

/// Ground truth of one hand in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandTruth {
    pub id: u32,
    #[serde(default)]
    pub side: Option<Side>,
    /// 21 joints in the MediaPipe order, millimetres in the camera frame; a joint that is
    /// unknown is `null`, and `null` for the whole list when no joint is known.
    #[serde(default)]
    pub joints: Option<Vec<Option<[f64; 3]>>>,
    /// Thumb, index, middle, ring, little: stretched out.
    #[serde(default)]
    pub extended: Option<[bool; 5]>,
    /// Thumb, index, middle, ring, little: tip seen by the sensor.
    #[serde(default)]
    pub visible_tips: Option<[bool; 5]>,
    #[serde(default)]
    pub letter: Option<String>,
}

/// The spec's tip joints, thumb first (in the 21-joint order, `hand::Joint` by name).
pub const TIP_JOINTS: [usize; 5] = [4, 8, 12, 16, 20];

/// Joint index of finger `f`'s tip (thumb = 0) in the 21-joint order.
pub const fn tip_joint(f: usize) -> usize {
    TIP_JOINTS[f]
}

impl HandTruth {
    /// The tips a fingertip tracker should report: `extended && visible_tips`, with a known
    /// position.
    pub fn scored_tips(&self) -> impl Iterator<Item = (usize, [f64; 3])> + '_ {
        (0..5).filter_map(move |f| {
            let ext = self.extended.map(|e| e[f])?;
            let vis = self.visible_tips.map(|v| v[f])?;
            if !(ext && vis) {
                return None;
            }
            let p = self.joints.as_ref()?.get(tip_joint(f)).copied().flatten()?;
            Some((f, p))
        })
    }

    /// A palm position for pairing hands: the mean of the wrist and the four finger MCPs
    /// where known, else the mean of whatever joints are known.
    pub fn palm_estimate(&self) -> Option<[f64; 3]> {
        let joints = self.joints.as_ref()?;
        let mean = |idx: &mut dyn Iterator<Item = usize>| {
            let mut s = [0.0; 3];
            let mut n = 0.0;
            for i in idx {
                if let Some(Some(p)) = joints.get(i) {
                    for k in 0..3 {
                        s[k] += p[k];
                    }
                    n += 1.0;
                }
            }
            (n > 0.0).then(|| [s[0] / n, s[1] / n, s[2] / n])
        };
        mean(&mut [0usize, 5, 9, 13, 17].into_iter()).or_else(|| mean(&mut (0..joints.len())))
    }
}

/// One labelled gesture interval of `gestures.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GestureLabel {
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub letter: Option<String>,
    #[serde(default)]
    pub hands: Vec<u32>,
    pub start_ms: f64,
    pub end_ms: f64,
}

/// The gesture kinds of the spec's table.
pub const GESTURE_KINDS: [&str; 8] = ["swipe", "zoom", "push", "select", "grasp", "window", "rotate", "letter"];

impl GestureLabel {
    /// Check the label against the spec's table.
    pub fn validate(&self) -> Result<(), String> {
        let dir = self.direction.as_deref();
        let ok_dir = |allowed: &[&str]| match dir {
            Some(d) if allowed.contains(&d) => Ok(()),
            other => Err(format!("{} needs a direction of {:?}, got {:?}", self.kind, allowed, other)),
        };
        match self.kind.as_str() {
            "swipe" => ok_dir(&["left", "right", "up", "down"])?,
            "zoom" => ok_dir(&["in", "out"])?,
            "rotate" => ok_dir(&["cw", "ccw"])?,
            "push" => match self.shape.as_deref() {
                Some("open" | "point") => {}
                other => return Err(format!("push needs a shape of open or point, got {other:?}")),
            },
            "letter" => match self.letter.as_deref() {
                Some(l) if l.len() == 1 && "ABCDEFGHIKLMNOPQRSTUVWXY".contains(l) => {}
                other => return Err(format!("letter needs a letter A-Y without J and Z, got {other:?}")),
            },
            "select" | "grasp" | "window" => {}
            other => return Err(format!("unknown gesture kind {other:?}")),
        }
        if !(self.start_ms.is_finite() && self.end_ms.is_finite() && self.end_ms >= self.start_ms) {
            return Err(format!("interval [{}, {}] is not a forward time range", self.start_ms, self.end_ms));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_spec_example_with_nulls() {
        let line = r#"{"frame": 0, "t_ms": 0.0, "hands": [{"id": 0, "side": null, "joints": null, "extended": null, "visible_tips": null, "letter": "B"}]}"#;
        let t: FrameTruth = serde_json::from_str(line).expect("parse");
        assert_eq!(t.hands[0].letter.as_deref(), Some("B"));
        assert!(t.hands[0].joints.is_none());
        assert_eq!(t.hands[0].scored_tips().count(), 0);
    }

    #[test]
    fn scored_tips_need_extended_and_visible() {
        let mut joints = vec![None; 21];
        joints[tip_joint(1)] = Some([1.0, 2.0, 3.0]);
        joints[tip_joint(2)] = Some([4.0, 5.0, 6.0]);
        let h = HandTruth {
            id: 0,
            side: Some(Side::Right),
            joints: Some(joints),
            extended: Some([false, true, true, false, false]),
            visible_tips: Some([true, true, false, true, true]),
            letter: None,
        };
        let tips: Vec<_> = h.scored_tips().collect();
        assert_eq!(tips, vec![(1, [1.0, 2.0, 3.0])]);
    }

    #[test]
    fn gesture_labels_are_checked_against_the_table() {
        let mut g = GestureLabel {
            kind: "swipe".into(),
            direction: Some("left".into()),
            shape: None,
            letter: None,
            hands: vec![0],
            start_ms: 1000.0,
            end_ms: 1400.0,
        };
        assert!(g.validate().is_ok());
        g.direction = Some("in".into());
        assert!(g.validate().is_err());
        g.kind = "letter".into();
        g.letter = Some("J".into());
        assert!(g.validate().is_err());
    }
}

//! Thresholds of every recogniser, with defaults. Loaded from TOML (`[swipe]`, `[push]`, ...);
//! an unknown key is refused with its name. docs/configuration.md explains each key.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct GestureConfig {
    pub pose: PoseConfig,
    pub swipe: SwipeConfig,
    pub push: PushConfig,
    pub zoom: ZoomConfig,
    pub window: WindowConfig,
    pub cursor: CursorConfig,
    pub grasp: GraspConfig,
    pub rotate: RotateConfig,
    pub letter: LetterConfig,
    pub touch: TouchConfig,
}

/// How a hand's finger count is steadied before the recognisers read it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PoseConfig {
    /// A new finger count counts once it has held this long.
    pub count_stable_ms: f64,
    /// Two tips are a thumb-and-index "L" (cursor pose) when the angle between them, seen from
    /// the palm, is at least this.
    pub cursor_min_angle_deg: f32,
    /// ...and, with the fingers unknown, when the nearer tip lies at least this fraction of
    /// the further one's distance from the palm (image plane): an extended thumb reaches most
    /// of the way the index does; a curled thumb or a knuckle beside the palm does not.
    pub cursor_min_reach_ratio: f32,
    /// A two-handed gesture survives its pose lapsing (a finger count flickering) this long.
    pub pose_grace_ms: f64,
    /// A hand missing from the input this long is gone (its gestures end); shorter gaps are
    /// bridged.
    pub lost_grace_ms: f64,
    /// A palm jumping further than this between two frames is taken for another hand: the
    /// hand's motion and shape history start afresh.
    pub jump_reset_mm: f32,
}

impl Default for PoseConfig {
    fn default() -> Self {
        PoseConfig {
            count_stable_ms: 70.0,
            cursor_min_angle_deg: 45.0,
            cursor_min_reach_ratio: 0.5,
            pose_grace_ms: 200.0,
            lost_grace_ms: 150.0,
            jump_reset_mm: 100.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwipeConfig {
    pub enabled: bool,
    /// The palm must have moved this far along the swipe's axis within `window_ms`.
    pub min_distance_mm: f32,
    /// Vertical swipes are shorter strokes.
    pub min_distance_vertical_mm: f32,
    /// The palm's speed along the axis at the moment of recognition.
    pub min_speed_mm_s: f32,
    /// The speed is the palm's mean over this last stretch of the motion (ms): a tracker's
    /// instantaneous velocity of a far hand jumps with depth noise.
    pub speed_window_ms: f64,
    pub window_ms: f64,
    /// The axis' displacement over the other image axis' and over the depth change.
    pub dominance: f32,
    /// No second swipe by the same hand within this time.
    pub cooldown_ms: f64,
    /// The opposite direction (the return stroke) is blocked until the hand has rested or
    /// this time has passed.
    pub return_block_ms: f64,
    /// Speed below which the hand counts as resting.
    pub rest_speed_mm_s: f32,
    /// The user's other hand joins the swipe when it moved at least this fraction of the
    /// distance the same way.
    pub partner_fraction: f32,
    /// A hand that swipes the way its partner swiped at most this long ago (ms) completes
    /// the partner's stroke (it lagged, and was not named in it): no second event.
    pub partner_join_ms: f64,
    /// A stroke (or push) whose largest single-frame step is more than this fraction of its
    /// displacement is a tracking glitch, not a motion.
    pub max_step_fraction: f32,
    /// ...unless (with `tips_witness`) the tips seen from frame to frame moved the same way,
    /// at least `witness_agreement` times as far, and in steps none larger than that
    /// fraction of theirs: the palm centre caught up with a hand that really moved.
    pub tips_witness: bool,
    pub witness_agreement: f32,
}

impl Default for SwipeConfig {
    fn default() -> Self {
        SwipeConfig {
            enabled: true,
            min_distance_mm: 65.0,
            min_distance_vertical_mm: 50.0,
            min_speed_mm_s: 450.0,
            speed_window_ms: 100.0,
            window_ms: 300.0,
            dominance: 2.0,
            cooldown_ms: 450.0,
            return_block_ms: 900.0,
            rest_speed_mm_s: 150.0,
            partner_fraction: 0.5,
            partner_join_ms: 250.0,
            max_step_fraction: 0.5,
            tips_witness: true,
            witness_agreement: 0.75,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PushConfig {
    pub enabled: bool,
    /// Motion towards the sensor within `window_ms`.
    pub min_distance_mm: f32,
    pub min_speed_mm_s: f32,
    pub window_ms: f64,
    /// Depth change over lateral motion.
    pub dominance: f32,
    pub cooldown_ms: f64,
    /// An open-hand push needs at least this many fingers at its start; a point push exactly one.
    pub open_min_fingers: u8,
    /// The palm's depth path within the window at most this many times its net approach.
    pub max_path_ratio: f32,
    /// One frame's step at most this fraction of the window's net approach: a larger one is
    /// the palm centre jumping (onto curled fingers, the wrist), not the hand moving...
    pub max_step_fraction: f32,
    /// ...unless the hand's surface depth (where the input gives it) moved at least this
    /// fraction as far the same way in that frame: a fast push moves 30-40 mm in one frame,
    /// its whole surface with it.
    pub step_follow: f32,
    /// Where the palm centre's depth jitters too much for the tests above (a hand so near
    /// the sensor that it fills the image), the hand's surface depth may carry the push: it
    /// must approach `min_distance_mm`, one way and in several steps, and the palm's approach
    /// agree with it within this factor (palm/surface between it and its inverse).
    pub surface_agreement: f32,
    /// Where the input gives the hand's mean surface depth, it must approach by at least
    /// this fraction of the palm's approach: curling fingers that cover the palm centre move
    /// its depth, not the whole hand's (0 turns the test off).
    pub min_hand_fraction: f32,
}

impl Default for PushConfig {
    fn default() -> Self {
        PushConfig {
            enabled: true,
            min_distance_mm: 40.0,
            min_speed_mm_s: 250.0,
            window_ms: 300.0,
            dominance: 1.5,
            cooldown_ms: 700.0,
            open_min_fingers: 3,
            max_path_ratio: 2.0,
            max_step_fraction: 0.5,
            step_follow: 0.7,
            surface_agreement: 0.75,
            min_hand_fraction: 0.5,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZoomConfig {
    pub enabled: bool,
    /// Begins when the hands' distance has changed this much from where it rested...
    pub min_change_mm: f32,
    /// ...and by this ratio.
    pub min_ratio: f32,
    /// The distance is at rest while it changes slower than this.
    pub rest_speed_mm_s: f32,
    /// Ends after the distance has rested this long.
    pub end_rest_ms: f64,
}

impl Default for ZoomConfig {
    fn default() -> Self {
        ZoomConfig { enabled: true, min_change_mm: 35.0, min_ratio: 0.12, rest_speed_mm_s: 60.0, end_rest_ms: 250.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindowConfig {
    pub enabled: bool,
    /// Begins when the span between the hands has grown this much from where it rested...
    pub min_growth_mm: f32,
    /// ...and by this ratio.
    pub min_ratio: f32,
    pub rest_speed_mm_s: f32,
    /// Ends after the span has rested this long (the window is then fixed).
    pub end_rest_ms: f64,
}

impl Default for WindowConfig {
    fn default() -> Self {
        WindowConfig { enabled: true, min_growth_mm: 40.0, min_ratio: 0.12, rest_speed_mm_s: 60.0, end_rest_ms: 350.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CursorConfig {
    pub enabled: bool,
    /// The thumb-and-index pose must hold this long before the cursor appears.
    pub begin_hold_ms: f64,
    /// Retracting the thumb selects only after the cursor has lived this long.
    pub min_cursor_ms: f64,
    /// The hand's speed must be below this when the thumb retracts.
    pub max_select_speed_mm_s: f32,
}

impl Default for CursorConfig {
    fn default() -> Self {
        CursorConfig { enabled: true, begin_hold_ms: 150.0, min_cursor_ms: 300.0, max_select_speed_mm_s: 250.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspConfig {
    pub enabled: bool,
    /// The open hand before: this many fingers (on average within half a finger)...
    pub open_min_fingers: u8,
    /// ...over at least this long...
    pub open_hold_ms: f64,
    /// ...at most this long before the hand is closed.
    pub max_close_ms: f64,
    /// A hand whose count over `open_hold_ms` averages at least `weak_open_fingers`, with at
    /// least one frame showing `open_min_fingers` (an open hand far from the sensor, whose
    /// count flickers between three and five), is open too, but its grasp must then stay
    /// closed for `weak_closed_ms` (a scratching hand's curl lasts less). `weak_closed_ms` 0
    /// turns this off.
    pub weak_open_fingers: f32,
    pub weak_closed_ms: f64,
    /// Closed: every frame of this window shows no tip, or one tip (a knuckle or the thumb
    /// on a fist)...
    pub closed_window_ms: f64,
    /// ...nearer the palm than this fraction of the open hand's tips (an extended index is
    /// not a fist).
    pub closed_reach: f32,
    /// ...and, where the input gives the hand's extent, reaching less far than this fraction
    /// of the open hand's extent (tips lost by the tracker are no fist).
    pub closed_extent: f32,
    /// ...or further than this multiple of it (a fist whose forearm the tracker counted as
    /// hand: an open hand that only lost its tips keeps its extent). 0 turns this off.
    pub closed_extent_up: f32,
    /// No grasp while another hand's palm lies nearer than this (mm, 3D): a hand the tracker
    /// splits in two (pushed up to the sensor) loses its fingers to the other half, which is
    /// no fist. 0 turns the test off.
    pub near_hand_mm: f32,
    /// No grasp by a hand that pushed at most this long ago (ms): pushed up to the sensor,
    /// its fingers run off the image or merge, which looks like closing.
    pub after_push_ms: f64,
    pub cooldown_ms: f64,
}

impl Default for GraspConfig {
    fn default() -> Self {
        GraspConfig {
            enabled: true,
            open_min_fingers: 5,
            open_hold_ms: 250.0,
            max_close_ms: 450.0,
            weak_open_fingers: 3.5,
            weak_closed_ms: 300.0,
            closed_window_ms: 150.0,
            closed_reach: 0.75,
            closed_extent: 0.8,
            closed_extent_up: 1.15,
            near_hand_mm: 100.0,
            after_push_ms: 500.0,
            cooldown_ms: 800.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RotateConfig {
    pub enabled: bool,
    /// Fingers needed for the hand's angle to be measured (an open hand).
    pub min_fingers: u8,
    /// Begins when the hand has turned this far from where it rested.
    pub begin_deg: f32,
    pub rest_speed_deg_s: f32,
    /// The roll rate is measured over this window (ms).
    pub rate_window_ms: f64,
    pub end_rest_ms: f64,
    /// Lateral palm speed above which turning is not counted (it is a swipe or a wave).
    pub max_palm_speed_mm_s: f32,
    /// The roll's path since it last rested at most this many times its net turn.
    pub max_path_ratio: f32,
    /// A rotation also ends when the hand turns back this far from the furthest it turned
    /// (a turn one way, then the other, with no rest the roll rate shows between: a far
    /// hand's noisy tips); the turn back can begin a rotation of its own. 0 turns this off.
    pub reverse_deg: f32,
}

impl Default for RotateConfig {
    fn default() -> Self {
        RotateConfig {
            enabled: true,
            min_fingers: 4,
            begin_deg: 40.0,
            rest_speed_deg_s: 25.0,
            rate_window_ms: 200.0,
            end_rest_ms: 250.0,
            max_palm_speed_mm_s: 300.0,
            max_path_ratio: 1.5,
            reverse_deg: 25.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LetterConfig {
    pub enabled: bool,
    /// A letter begins once held with at least `on_confidence` for `hold_ms`...
    pub on_confidence: f32,
    pub hold_ms: f64,
    /// ...and ends once absent or below `off_confidence` for `release_ms`.
    pub off_confidence: f32,
    pub release_ms: f64,
    /// The hand must be this still.
    pub max_speed_mm_s: f32,
}

impl Default for LetterConfig {
    fn default() -> Self {
        LetterConfig { enabled: true, on_confidence: 0.6, hold_ms: 250.0, off_confidence: 0.4, release_ms: 150.0, max_speed_mm_s: 200.0 }
    }
}

/// The interaction box: the volume in front of the user that maps onto the screen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TouchConfig {
    pub enabled: bool,
    /// Near corner: smallest camera x, y, z in mm.
    pub box_min_mm: [f32; 3],
    /// Far corner: largest camera x, y, z in mm.
    pub box_max_mm: [f32; 3],
    /// Mirror x so that the user's left is the screen's left (the spec's convention).
    pub mirror: bool,
    /// A touch whose fingertip goes missing lives this long (ms), moving on as it moved,
    /// before it is lifted: a tip the tracker misses for a frame or a few does not make
    /// clients see a tap. 0 lifts it at once.
    pub grace_ms: f64,
    /// A new fingertip this close (mm) to where a held touch was carries that touch on: the
    /// tracker lost the finger and found it again under a new id. 0 turns it off.
    pub takeover_mm: f32,
    /// A touch that has begun lives on while its tip is within the box grown by this
    /// fraction of each side (its position clamped to the screen), so that a tip at the
    /// box's edge does not go up and down; new touches begin inside the box.
    pub edge_margin: f32,
}

impl Default for TouchConfig {
    fn default() -> Self {
        TouchConfig {
            enabled: true,
            box_min_mm: [-350.0, -250.0, 150.0],
            box_max_mm: [350.0, 250.0, 1800.0],
            mirror: true,
            grace_ms: 150.0,
            takeover_mm: 40.0,
            edge_margin: 0.05,
        }
    }
}

impl TouchConfig {
    /// Camera millimetres to normalised screen coordinates and box depth; `None` outside the box.
    pub fn to_screen(&self, p: [f32; 3]) -> Option<[f32; 3]> {
        self.to_screen_within(p, 0.0)
    }

    /// As `to_screen`, with the box grown by `margin` of each side; what lies in the margin
    /// is clamped to the screen's edge.
    pub fn to_screen_within(&self, p: [f32; 3], margin: f32) -> Option<[f32; 3]> {
        let mut out = [0.0; 3];
        for i in 0..3 {
            let (lo, hi) = (self.box_min_mm[i], self.box_max_mm[i]);
            let f = (p[i] - lo) / (hi - lo);
            if !(-margin..=1.0 + margin).contains(&f) {
                return None;
            }
            out[i] = f.clamp(0.0, 1.0);
        }
        if self.mirror {
            out[0] = 1.0 - out[0];
        }
        Some(out)
    }
    /// As `to_screen` but clamped to the box (for cursors and rectangles).
    pub fn to_screen_clamped(&self, p: [f32; 3]) -> [f32; 2] {
        let mut q = p;
        for i in 0..3 {
            q[i] = p[i].clamp(self.box_min_mm[i], self.box_max_mm[i]);
        }
        self.to_screen(q).map_or([0.5, 0.5], |s| [s[0], s[1]])
    }
}

impl GestureConfig {
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let c: GestureConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate()?;
        Ok(c)
    }

    pub fn validate(&self) -> Result<(), String> {
        let t = &self.touch;
        for i in 0..3 {
            if !(t.box_min_mm[i].is_finite() && t.box_max_mm[i].is_finite() && t.box_max_mm[i] > t.box_min_mm[i]) {
                return Err(format!("touch.box_max_mm[{i}] must be greater than touch.box_min_mm[{i}]"));
            }
        }
        let positive = [
            ("swipe.min_distance_mm", self.swipe.min_distance_mm),
            ("swipe.min_distance_vertical_mm", self.swipe.min_distance_vertical_mm),
            ("swipe.window_ms", self.swipe.window_ms as f32),
            ("push.min_distance_mm", self.push.min_distance_mm),
            ("push.window_ms", self.push.window_ms as f32),
            ("zoom.min_change_mm", self.zoom.min_change_mm),
            ("window.min_growth_mm", self.window.min_growth_mm),
            ("rotate.begin_deg", self.rotate.begin_deg),
            ("swipe.witness_agreement", self.swipe.witness_agreement),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{k} must be positive"));
            }
        }
        if self.swipe.window_ms > 1500.0 || self.push.window_ms > 1500.0 {
            return Err("swipe.window_ms and push.window_ms must be at most 1500 (the history kept)".into());
        }
        if !(0.0..=1.0).contains(&self.pose.cursor_min_reach_ratio) {
            return Err("pose.cursor_min_reach_ratio must be between 0 and 1".into());
        }
        if !(self.push.max_step_fraction.is_finite() && self.push.max_step_fraction > 0.0 && self.push.step_follow.is_finite()) {
            return Err("push.max_step_fraction must be positive and push.step_follow a number".into());
        }
        if !(self.push.surface_agreement > 0.0 && self.push.surface_agreement <= 1.0) {
            return Err("push.surface_agreement must be in (0, 1]".into());
        }
        if !(0.0..=1.0).contains(&self.push.min_hand_fraction) {
            return Err("push.min_hand_fraction must be between 0 and 1".into());
        }
        if !((0.0..=1500.0).contains(&self.grasp.weak_closed_ms) && self.grasp.weak_open_fingers.is_finite()) {
            return Err("grasp.weak_closed_ms must be between 0 and 1500 (the history kept) and grasp.weak_open_fingers a number".into());
        }
        if !(t.grace_ms.is_finite() && t.grace_ms >= 0.0 && t.takeover_mm.is_finite() && t.takeover_mm >= 0.0) {
            return Err("touch.grace_ms and touch.takeover_mm must be 0 or more".into());
        }
        if !(0.0..=0.5).contains(&t.edge_margin) {
            return Err("touch.edge_margin must be between 0 and 0.5".into());
        }
        if self.letter.off_confidence > self.letter.on_confidence {
            return Err("letter.off_confidence must not exceed letter.on_confidence".into());
        }
        Ok(())
    }
}

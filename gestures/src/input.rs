//! What the gesture layer reads: one frame of tracked hands. Any hand tracker can fill it.
//! The caller owns and reuses the buffers (`hands`, each hand's `tips`), so a steady stream
//! allocates nothing.

use serde::{Deserialize, Serialize};

/// A hand's side, the user's own (a right hand is the user's right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

/// Finger identity, when the tracker knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Finger {
    Thumb,
    Index,
    Middle,
    Ring,
    Little,
}

/// One fingertip track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipInput {
    /// Track id, stable while the tip is tracked.
    pub id: u32,
    /// Millimetres in the camera frame (x right in the image, y down, z away from the sensor).
    pub pos_mm: [f32; 3],
    pub finger: Option<Finger>,
}

/// A static fingerspelling letter and the recogniser's confidence in it (0..1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LetterInput {
    pub letter: char,
    pub confidence: f32,
}

/// One tracked hand.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HandInput {
    /// Track id of the hand, stable across frames.
    pub id: u32,
    /// The user the hand belongs to; hands of one user make two-handed gestures.
    pub user: u32,
    pub side: Option<Side>,
    /// Palm centre, millimetres in the camera frame.
    pub palm_mm: [f32; 3],
    /// Palm velocity, mm/s in the camera frame.
    pub palm_vel_mm_s: [f32; 3],
    /// Fingertip tracks of the extended fingers.
    pub tips: Vec<TipInput>,
    /// Number of extended fingers (usually `tips.len()`; more when some are out of view).
    pub extended: u8,
    /// Where extended fingers whose tips are out of view leave the image (mm, camera
    /// frame), when the tracker knows: a hand near the sensor with its index held up off the
    /// image. `extended` counts them.
    pub unseen_mm: Vec<[f32; 3]>,
    /// How far the hand reaches from the palm centre (mm), when the tracker measures it: a
    /// fist reaches much less far than an open hand, whatever tips were found.
    pub extent_mm: Option<f32>,
    /// Mean depth of the hand's surface (mm), when the tracker measures it: it moves with the
    /// whole hand, not with a palm centre that curling fingers cover.
    pub depth_mm: Option<f32>,
    /// The tracker's own view that the hand is closed (a fist), when it has one: a fist
    /// pointed at the sensor can hide its shape from the tips and extent alone.
    pub closed: Option<bool>,
    /// The 21 joints of the spec's order, when a model fit supplies them.
    pub joints: Option<[[f32; 3]; 21]>,
    pub letter: Option<LetterInput>,
}

/// One frame: a timestamp and the hands in it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameInput {
    pub t_ms: f64,
    pub hands: Vec<HandInput>,
}

impl HandInput {
    /// Everything finite? Hands that are not are ignored for the frame.
    pub fn is_finite(&self) -> bool {
        self.palm_mm.iter().chain(&self.palm_vel_mm_s).all(|v| v.is_finite())
            && self.tips.iter().all(|t| t.pos_mm.iter().all(|v| v.is_finite()))
    }
}

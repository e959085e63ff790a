//! The per-hand seam between stages: what the stages know of one hand in one frame. The
//! fingertip detector fills the palm, the tips and the [`HandFacts`]; the hand-part forest
//! fills [`HandEstimate::parts`] and can vote a [`Letter`]; the model fit fills
//! [`HandEstimate::joints`], with finger identities. The tracker reads only this type, so a
//! new stage fills its slot and nothing downstream changes. Stages keep their own internals
//! (the detector's candidates, say) in their own types.

use serde::Serialize;

use crate::hand::{Finger, JOINT_COUNT};

/// Hand observations per frame the engine reserves room for (blobs × arms).
pub const MAX_OBSERVATIONS: usize = 32;

/// A detected fingertip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tip {
    pub pos_mm: [f32; 3],
    pub px: [f32; 2],
    /// Distance from the palm centre over the fist sphere's radius (> 1): how clearly the
    /// finger stands out. Knuckles that pass the sphere barely pass it.
    pub strength: f32,
    /// The finger it belongs to, where a stage has named it.
    pub finger: Option<Finger>,
}

/// What one frame shows of a hand besides its palm centre and its tips.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HandFacts {
    /// Inscribed radius of the palm (mm): half the palm width.
    pub palm_radius_mm: f32,
    /// How far the hand reaches from the palm centre (mm, 3D): its furthest point that is
    /// not forearm. An open hand reaches about twice as far as a fist, whatever the tips.
    pub extent_mm: f32,
    /// Mean depth of the hand's surface (mm), 0 when not measured. Steadier than the palm
    /// centre's depth, which jumps by a finger's thickness when curling fingers cover it.
    pub depth_mm: f32,
    /// Extended fingers that run off the image (their tips unseen, so not among the tips).
    pub border_tips: u8,
    /// Where each of them leaves the image (mm, camera frame): the first `border_tips`.
    pub border_mm: [[f32; 3]; 5],
    /// The hand looks closed: curled fingers, no fingertip.
    pub closed: bool,
    /// The palm lies outside the image: the palm position is where the fingers enter it,
    /// and only the tips are this hand's.
    pub partial: bool,
}

/// One labelled pixel of a hand: its index in the image (row-major) and its part label
/// (`crate::hand::part`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PartPixel {
    pub pixel: u32,
    pub part: u8,
}

/// The 21 joints in the spec's order (`crate::hand::Joint`), mm, camera frame.
pub type Joints = [[f32; 3]; JOINT_COUNT];

/// A fingerspelling letter and how sure the stage that voted it is (0-1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Letter {
    pub letter: char,
    pub confidence: f32,
}

/// One hand in one frame, as the stages so far have estimated it.
#[derive(Debug, Clone, Default)]
pub struct HandEstimate {
    pub palm_mm: [f32; 3],
    pub palm_px: [f32; 2],
    pub facts: HandFacts,
    pub tips: Vec<Tip>,
    /// Per-pixel part labels of the hand (empty until the forest runs).
    pub parts: Vec<PartPixel>,
    /// The fitted skeleton (none until the model fit runs).
    pub joints: Option<Joints>,
    pub letter: Option<Letter>,
}

impl HandEstimate {
    /// Forget everything but the buffers' room.
    pub fn clear(&mut self) {
        self.tips.clear();
        self.parts.clear();
        self.facts = HandFacts::default();
        self.joints = None;
        self.letter = None;
    }
}

impl AsRef<HandEstimate> for HandEstimate {
    fn as_ref(&self) -> &HandEstimate {
        self
    }
}

//! The hand model shared by the renderer and (later) the rapier3d model fit.
//!
//! - [`model`]: `HandShape` (proportions from ANSUR II and Buchholz et al. 1992, with scale
//!   and per-finger factors) and the 17 bodies: palm, 15 phalanx capsules, forearm.
//! - [`pose`]: `HandPose` (wrist position and orientation, 20 joint angles, forearm
//!   direction) and forward kinematics to the 21 joints in the spec's order and to the
//!   capsules the renderer casts rays against.
//! - [`skeleton`]: the fingers and the spec's 21 joints by name.
//! - [`shapes`]: named hand shapes (open, fist, point, cursor, counting) and the 24 static
//!   ASL letters, as joint angles.
//!
//! Hand frame (right hand): origin at the wrist joint, +y along the middle metacarpal
//! towards the fingers, +x towards the thumb, +z out of the palm. A left hand is the mirror
//! image (x negated) in the same frame. Millimetres throughout; angles in radians.

pub mod model;
pub mod pose;
pub mod shapes;
pub mod skeleton;

pub use model::{Body, Capsule, HandShape, BODY_COUNT};
pub use pose::{HandGeometry, HandPose};
pub use shapes::{letter_shape, named_shape, Shape, LETTERS, SHAPE_NAMES};
pub use skeleton::{Finger, FingerJoints, Joint, FINGERS, JOINT_COUNT};

/// Fingers in the spec's order.
pub const FINGER_NAMES: [&str; 5] = ["thumb", "index", "middle", "ring", "little"];

/// Part labels of the spec: 0 background, 1 forearm, 2 palm, then three per digit.
pub mod part {
    pub const BACKGROUND: u8 = 0;
    pub const FOREARM: u8 = 1;
    pub const PALM: u8 = 2;
    /// Label of segment `s` (0 proximal, 1 middle, 2 distal) of finger `f` (thumb = 0).
    pub const fn digit(f: usize, s: usize) -> u8 {
        (3 + 3 * f + s) as u8
    }
    pub const UNKNOWN: u8 = 255;

    /// A short name of label `l`: "bg", "arm", "palm", then finger and segment ("T1" is the
    /// thumb's proximal segment, "L3" the little finger's distal one).
    pub fn name(l: u8) -> String {
        match l {
            BACKGROUND => "bg".into(),
            FOREARM => "arm".into(),
            PALM => "palm".into(),
            3..=17 => format!("{}{}", ["T", "I", "M", "R", "L"][(l as usize - 3) / 3], (l - 3) % 3 + 1),
            _ => "?".into(),
        }
    }
}

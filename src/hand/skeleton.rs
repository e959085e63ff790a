//! The hand's skeleton by name: its five fingers and its 21 joints in the spec's order (the
//! MediaPipe Hands order: the wrist, then four joints per finger from the base to the tip).
//! Code that picks a joint or a finger names it here rather than computing an index.

use serde::Serialize;

use super::model::{Body, BODY_COUNT};
use super::part;

/// A finger (the gesture layer's type, thumb first in the spec's order).
pub use touchless_gestures::Finger;

/// The fingers in the spec's order.
pub const FINGERS: [Finger; 5] = [Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring, Finger::Little];

/// A finger's place in the skeleton.
pub trait FingerJoints: Copy {
    /// 0 for the thumb … 4 for the little finger.
    fn index(self) -> usize;
    fn name(self) -> &'static str;
    /// The finger's four joints from its base to its tip: for the thumb CMC, MCP, IP and
    /// tip; for the others MCP, PIP, DIP and tip.
    fn joints(self) -> [Joint; 4];
    fn tip(self) -> Joint {
        self.joints()[3]
    }
}

impl FingerJoints for Finger {
    fn index(self) -> usize {
        self as usize
    }
    fn name(self) -> &'static str {
        super::FINGER_NAMES[self as usize]
    }
    fn joints(self) -> [Joint; 4] {
        let b = 1 + 4 * self as usize;
        [Joint::ALL[b], Joint::ALL[b + 1], Joint::ALL[b + 2], Joint::ALL[b + 3]]
    }
}

/// A joint of the spec's 21, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Joint {
    Wrist,
    ThumbCmc,
    ThumbMcp,
    ThumbIp,
    ThumbTip,
    IndexMcp,
    IndexPip,
    IndexDip,
    IndexTip,
    MiddleMcp,
    MiddlePip,
    MiddleDip,
    MiddleTip,
    RingMcp,
    RingPip,
    RingDip,
    RingTip,
    LittleMcp,
    LittlePip,
    LittleDip,
    LittleTip,
}

/// How many joints the spec's skeleton has.
pub const JOINT_COUNT: usize = 21;

impl Joint {
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::Wrist,
        Joint::ThumbCmc,
        Joint::ThumbMcp,
        Joint::ThumbIp,
        Joint::ThumbTip,
        Joint::IndexMcp,
        Joint::IndexPip,
        Joint::IndexDip,
        Joint::IndexTip,
        Joint::MiddleMcp,
        Joint::MiddlePip,
        Joint::MiddleDip,
        Joint::MiddleTip,
        Joint::RingMcp,
        Joint::RingPip,
        Joint::RingDip,
        Joint::RingTip,
        Joint::LittleMcp,
        Joint::LittlePip,
        Joint::LittleDip,
        Joint::LittleTip,
    ];

    /// The joint's index in the spec's order.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The finger the joint belongs to (`None` for the wrist).
    pub const fn finger(self) -> Option<Finger> {
        match self {
            Joint::Wrist => None,
            j => Some(FINGERS[(j as usize - 1) / 4]),
        }
    }

    /// The joint it hangs from: the wrist for each finger's base joint.
    pub const fn parent(self) -> Option<Joint> {
        match self {
            Joint::Wrist => None,
            j if (j as usize - 1) % 4 == 0 => Some(Joint::Wrist),
            j => Some(Joint::ALL[j as usize - 1]),
        }
    }
}

/// Joint limits in degrees, `[min, max]` per angle of `HandPose::fingers`: for the thumb
/// `[cmc_flex, cmc_abd, mcp_flex, ip_flex]`, for the fingers `[mcp_flex, mcp_abd, pip_flex,
/// dip_flex]` (Lin et al. 2000 static limits, Sancho-Bru abduction and thumb ranges;
/// `hand-model-facts.md` §3).
pub const LIMITS: [[[f32; 2]; 4]; 5] = [
    [[-25.0, 60.0], [-30.0, 60.0], [-10.0, 80.0], [-15.0, 80.0]],
    [[-20.0, 90.0], [-15.0, 42.0], [0.0, 110.0], [-10.0, 90.0]],
    [[-20.0, 90.0], [-8.0, 35.0], [0.0, 110.0], [-10.0, 90.0]],
    [[-20.0, 90.0], [-20.0, 14.0], [0.0, 110.0], [-20.0, 90.0]],
    [[-20.0, 90.0], [-40.0, 30.0], [0.0, 110.0], [-30.0, 90.0]],
];

/// Where a joint sits, from the hand shape (`super::HandShape`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Place {
    /// The wrist: the hand frame's origin.
    Origin,
    /// A finger's base joint, at `model::BASE_JOINT` in the palm (the thumb's CMC lifted
    /// off the palm's plane).
    Base(Finger),
    /// One segment (`HandShape::segment_length`, 0 proximal … 2 distal) along its parent's
    /// +y axis.
    Along(Finger, u8),
}

/// A joint's frame at rest, before its angles: each finger's base frame is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rest {
    /// The parent's frame (no turn; the wrist's is the hand frame).
    Parent,
    /// Splayed about the palm's normal by this many degrees (+ towards the thumb).
    Splay(f32),
    /// The thumb's base: turned `out` degrees towards +x, then pronated by `pronation`.
    Thumb { out: f32, pronation: f32 },
}

/// An axis a joint turns about, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Flexion: about +x, curling towards the palm (+z).
    Flex,
    /// Abduction: about -z, + towards the thumb (for the thumb, away from the index).
    Abduct,
}

/// One degree of freedom: its axis, and the pose angle that drives it,
/// `HandPose::fingers[finger][angle]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dof {
    pub axis: Axis,
    pub finger: Finger,
    pub angle: usize,
}

impl Dof {
    /// Its range (degrees).
    pub fn limits_deg(&self) -> [f32; 2] {
        LIMITS[self.finger.index()][self.angle]
    }
}

/// A row of the joint table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointDef {
    pub joint: Joint,
    pub parent: Option<Joint>,
    pub place: Place,
    pub rest: Rest,
    /// Turned in this order after the rest frame.
    pub dofs: &'static [Dof],
}

const fn flex(finger: Finger, angle: usize) -> Dof {
    Dof { axis: Axis::Flex, finger, angle }
}
const fn abduct(finger: Finger, angle: usize) -> Dof {
    Dof { axis: Axis::Abduct, finger, angle }
}

/// The joint table's rows: the wrist, then per finger its base joint (abduction, then
/// flexion), two flexing joints and its tip.
macro_rules! joint_table {
    ($($f:ident: $rest:expr, [$base:ident, $mid:ident, $end:ident, $tip:ident]);*) => {
        [
            JointDef { joint: Joint::Wrist, parent: None, place: Place::Origin, rest: Rest::Parent, dofs: &[] },
            $(
                JointDef {
                    joint: Joint::$base,
                    parent: Some(Joint::Wrist),
                    place: Place::Base(Finger::$f),
                    rest: $rest,
                    dofs: &[abduct(Finger::$f, 1), flex(Finger::$f, 0)],
                },
                JointDef {
                    joint: Joint::$mid,
                    parent: Some(Joint::$base),
                    place: Place::Along(Finger::$f, 0),
                    rest: Rest::Parent,
                    dofs: &[flex(Finger::$f, 2)],
                },
                JointDef {
                    joint: Joint::$end,
                    parent: Some(Joint::$mid),
                    place: Place::Along(Finger::$f, 1),
                    rest: Rest::Parent,
                    dofs: &[flex(Finger::$f, 3)],
                },
                JointDef { joint: Joint::$tip, parent: Some(Joint::$end), place: Place::Along(Finger::$f, 2), rest: Rest::Parent, dofs: &[] },
            )*
        ]
    };
}

/// The joint table, in the spec's order: forward kinematics (`HandPose::geometry_into`)
/// walks it from the wrist out, and the model fit builds its joints from it. Fingers fan
/// slightly at rest; the thumb turns out and pronates.
pub const JOINTS: [JointDef; JOINT_COUNT] = joint_table!(
    Thumb: Rest::Thumb { out: 40.0, pronation: -50.0 }, [ThumbCmc, ThumbMcp, ThumbIp, ThumbTip];
    Index: Rest::Splay(4.0), [IndexMcp, IndexPip, IndexDip, IndexTip];
    Middle: Rest::Splay(0.0), [MiddleMcp, MiddlePip, MiddleDip, MiddleTip];
    Ring: Rest::Splay(-5.0), [RingMcp, RingPip, RingDip, RingTip];
    Little: Rest::Splay(-11.0), [LittleMcp, LittlePip, LittleDip, LittleTip]
);

/// A capsule of the model, by what it is made from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CapsuleDef {
    /// Segment `seg` of a finger, from its joint to the next (the tip's capsule ends its
    /// radius short of the tip joint, the surface's extreme point).
    Phalanx(Finger, u8),
    /// A finger's metacarpal inside the palm, from the carpus to its base joint.
    Metacarpal(Finger),
    /// A transverse capsule across the base of the palm.
    Carpus,
    Forearm,
}

impl CapsuleDef {
    /// The body it belongs to.
    pub const fn body(self) -> Body {
        match self {
            CapsuleDef::Phalanx(f, seg) => Body::Phalanx { finger: f as u8, seg },
            CapsuleDef::Metacarpal(_) | CapsuleDef::Carpus => Body::Palm,
            CapsuleDef::Forearm => Body::Forearm,
        }
    }
}

const fn build_capsules() -> [CapsuleDef; 21] {
    let mut t = [CapsuleDef::Carpus; 21];
    let (mut n, mut f) = (0, 0);
    while f < 5 {
        let finger = FINGERS[f];
        let mut s = 0;
        while s < 3 {
            t[n] = CapsuleDef::Phalanx(finger, s as u8);
            n += 1;
            s += 1;
        }
        if f > 0 {
            t[n] = CapsuleDef::Metacarpal(finger);
            n += 1;
        }
        f += 1;
    }
    t[n] = CapsuleDef::Carpus;
    t[n + 1] = CapsuleDef::Forearm;
    t
}

/// Every capsule, in the order forward kinematics emits and the renderer casts them: each
/// finger's three phalanges then its metacarpal, the carpus, the forearm.
pub const CAPSULES: [CapsuleDef; 21] = build_capsules();

/// A row of the body table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDef {
    pub body: Body,
    /// The spec's part label of its pixels.
    pub part: u8,
}

const fn build_bodies() -> [BodyDef; BODY_COUNT] {
    let mut t = [BodyDef { body: Body::Palm, part: part::PALM }; BODY_COUNT];
    let mut f = 0;
    while f < 5 {
        let mut s = 0;
        while s < 3 {
            t[1 + 3 * f + s] = BodyDef { body: Body::Phalanx { finger: f as u8, seg: s as u8 }, part: part::digit(f, s) };
            s += 1;
        }
        f += 1;
    }
    t[BODY_COUNT - 1] = BodyDef { body: Body::Forearm, part: part::FOREARM };
    t
}

/// The 17 bodies in `Body::index` order, with their part labels: the renderer labels each
/// capsule's pixels with its body's part, and the model fit makes one rigid body of each.
pub const BODIES: [BodyDef; BODY_COUNT] = build_bodies();

impl BodyDef {
    /// The capsules that make it.
    pub fn capsules(&self) -> impl Iterator<Item = CapsuleDef> + '_ {
        CAPSULES.into_iter().filter(move |c| c.body() == self.body)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_follow_the_spec_order() {
        for (i, j) in Joint::ALL.iter().enumerate() {
            assert_eq!(j.index(), i);
        }
        assert_eq!(Finger::Thumb.tip(), Joint::ThumbTip);
        assert_eq!(Finger::Little.tip().index(), 20);
        assert_eq!(Finger::Index.joints(), [Joint::IndexMcp, Joint::IndexPip, Joint::IndexDip, Joint::IndexTip]);
        assert_eq!(Joint::MiddlePip.finger(), Some(Finger::Middle));
        assert_eq!(Joint::RingMcp.parent(), Some(Joint::Wrist));
        assert_eq!(Joint::RingDip.parent(), Some(Joint::RingPip));
        assert_eq!(Joint::Wrist.parent(), None);
        // Every finger's tip is the fourth joint after its base, in five blocks of four.
        let tips: Vec<usize> = FINGERS.iter().map(|f| f.tip().index()).collect();
        assert_eq!(tips, crate::depth::truth::TIP_JOINTS.to_vec(), "the truth's tip joints are the skeleton's");
    }

    #[test]
    fn the_tables_agree_with_the_names() {
        for (i, d) in JOINTS.iter().enumerate() {
            assert_eq!(d.joint.index(), i);
            assert_eq!(d.parent, d.joint.parent(), "{:?}", d.joint);
            // Every finger angle drives exactly one degree of freedom.
            for dof in d.dofs {
                assert_eq!(Some(dof.finger), d.joint.finger());
            }
        }
        let mut driven = [[0; 4]; 5];
        for dof in JOINTS.iter().flat_map(|d| d.dofs) {
            driven[dof.finger.index()][dof.angle] += 1;
        }
        assert_eq!(driven, [[1; 4]; 5]);
        for (i, b) in BODIES.iter().enumerate() {
            assert_eq!(b.body.index(), i);
            assert!(b.capsules().count() >= 1, "{:?} has no capsule", b.body);
        }
        assert_eq!(BODIES[0].capsules().count(), 5, "the palm: four metacarpals and the carpus");
        assert_eq!(BODIES.iter().map(|b| b.capsules().count()).sum::<usize>(), CAPSULES.len());
        assert_eq!(BODIES[Body::Phalanx { finger: 1, seg: 2 }.index()].part, part::digit(1, 2));
    }
}

//! Named hand shapes and the 24 static ASL fingerspelling letters, as joint angles.
//!
//! Letters follow the handshape table of `hand-model-facts.md` §4 (Lifeprint, Wikipedia,
//! docslib): finger codes E extended, F folded into the palm, C curved, H hooked, plus the
//! thumb's place, and an extra rotation for letters that differ by orientation (G, H
//! horizontal; P, Q palm down; C, O seen from the side). The sources give no measured
//! angles: the angles here are our reading of the descriptions, checked by rendering.

use super::pose::HandPose;

const DEG: f32 = std::f32::consts::PI / 180.0;

/// Names accepted by [`named_shape`].
pub const SHAPE_NAMES: [&str; 11] = ["open", "fist", "point", "cursor", "one", "two", "three", "four", "five", "flat", "relaxed"];

/// The 24 static letters.
pub const LETTERS: [char; 24] =
    ['A', 'B', 'C', 'D', 'E', 'F', 'G', 'H', 'I', 'K', 'L', 'M', 'N', 'O', 'P', 'Q', 'R', 'S', 'T', 'U', 'V', 'W', 'X', 'Y'];

/// A hand shape: joint angles in degrees and a rotation relative to the hand's orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Degrees, as [`HandPose::fingers`].
    pub fingers_deg: [[f32; 4]; 5],
    /// Extra (roll, pitch, yaw) in degrees, applied in the hand's own frame.
    pub extra_rot_deg: [f32; 3],
}

impl Shape {
    /// Joint angles in radians.
    pub fn angles(&self) -> [[f32; 4]; 5] {
        self.fingers_deg.map(|a| a.map(|d| d * DEG))
    }

    /// Apply to a pose (angles only).
    pub fn apply(&self, pose: &mut HandPose) {
        pose.fingers = self.angles();
        pose.clamp_to_limits();
    }
}

// Finger codes: [mcp_flex, mcp_abd, pip, dip].
const E: [f32; 4] = [4.0, 0.0, 4.0, 2.0];
const F: [f32; 4] = [85.0, 0.0, 100.0, 55.0];
const C: [f32; 4] = [35.0, 0.0, 50.0, 30.0];
const H: [f32; 4] = [5.0, 0.0, 95.0, 65.0];
const DRAPE: [f32; 4] = [70.0, 0.0, 85.0, 40.0];
const RELAX: [f32; 4] = [18.0, 0.0, 25.0, 12.0];

// Thumb codes: [cmc_flex, cmc_abd, mcp_flex, ip_flex].
const T_OUT: [f32; 4] = [0.0, 15.0, 5.0, 5.0];
const T_SIDE: [f32; 4] = [-5.0, 45.0, 0.0, 0.0];
const T_ALONG: [f32; 4] = [15.0, -28.0, 5.0, 5.0];
const T_ACROSS: [f32; 4] = [45.0, -15.0, 40.0, 30.0];
const T_FRONT: [f32; 4] = [40.0, -10.0, 35.0, 25.0];
const T_TUCK: [f32; 4] = [45.0, -20.0, 55.0, 45.0];
const T_BETWEEN: [f32; 4] = [25.0, 0.0, 30.0, 40.0];
const T_OPPOSE: [f32; 4] = [20.0, 10.0, 20.0, 20.0];
const T_TOUCH: [f32; 4] = [30.0, 0.0, 30.0, 30.0];
const T_RELAX: [f32; 4] = [10.0, 5.0, 15.0, 15.0];
// Tip beside the index, pointing along it (G, H, Q).
const T_PARALLEL: [f32; 4] = [25.0, -15.0, 0.0, 0.0];
// Tip on the folded ring finger (U, V).
const T_RING: [f32; 4] = [35.0, -5.0, 50.0, 20.0];
// Tip poking up between the folded index and middle fingers (T).
const T_POKE: [f32; 4] = [15.0, -5.0, 60.0, 0.0];
// Tip between the ring and little fingers, under the three draped ones (M).
const T_UNDER_THREE: [f32; 4] = [45.0, -30.0, 15.0, 50.0];

fn spread(mut f: [f32; 4], abd: f32) -> [f32; 4] {
    f[1] = abd;
    f
}

const fn shape(t: [f32; 4], i: [f32; 4], m: [f32; 4], r: [f32; 4], l: [f32; 4]) -> Shape {
    Shape { fingers_deg: [t, i, m, r, l], extra_rot_deg: [0.0; 3] }
}

/// A named shape (see [`SHAPE_NAMES`]), or a single letter `A`-`Y`.
pub fn named_shape(name: &str) -> Option<Shape> {
    let open = |n: usize| {
        let fs = [spread(E, 10.0), spread(E, 2.0), spread(E, -6.0), spread(E, -16.0)];
        let mut s = shape(T_OUT, F, F, F, F);
        let n = n.min(4);
        s.fingers_deg[1..=n].copy_from_slice(&fs[..n]);
        s
    };
    Some(match name {
        "open" | "five" => {
            let mut s = open(4);
            s.fingers_deg[0] = T_OUT;
            s
        }
        "flat" => shape(T_ALONG, E, E, E, E),
        "fist" => shape(T_FRONT, F, F, F, F),
        "point" | "one" => shape(T_FRONT, E, F, F, F),
        "cursor" => shape(T_SIDE, E, F, F, F),
        "two" => {
            let mut s = open(2);
            s.fingers_deg[0] = T_ACROSS;
            s
        }
        "three" => {
            let mut s = open(3);
            s.fingers_deg[0] = T_ACROSS;
            s
        }
        "four" => {
            let mut s = open(4);
            s.fingers_deg[0] = T_ACROSS;
            s
        }
        "relaxed" => shape(T_RELAX, RELAX, RELAX, RELAX, RELAX),
        l if l.len() == 1 => return letter_shape(l.chars().next()?),
        _ => return None,
    })
}

/// The static ASL letter `c` (A-Y without J and Z), right hand.
pub fn letter_shape(c: char) -> Option<Shape> {
    let mut s = match c.to_ascii_uppercase() {
        'A' => shape(T_ALONG, F, F, F, F),
        'B' => shape(T_ACROSS, E, E, E, E),
        'C' => shape(T_OPPOSE, C, C, C, C),
        'D' => shape(T_TOUCH, E, C, C, C),
        'E' => shape(T_TUCK, [60.0, 0.0, 95.0, 70.0], [60.0, 0.0, 95.0, 70.0], [60.0, 0.0, 95.0, 70.0], [60.0, 0.0, 95.0, 70.0]),
        'F' => shape(T_TOUCH, [40.0, 0.0, 55.0, 35.0], spread(E, 0.0), spread(E, -6.0), spread(E, -16.0)),
        'G' => shape(T_PARALLEL, E, F, F, F),
        'H' => shape(T_PARALLEL, E, E, F, F),
        'I' => shape(T_FRONT, F, F, F, E),
        'K' => shape(T_BETWEEN, spread(E, 8.0), [40.0, -4.0, 5.0, 2.0], F, F),
        'L' => shape(T_SIDE, E, F, F, F),
        'M' => shape(T_UNDER_THREE, DRAPE, DRAPE, DRAPE, F),
        'N' => shape([35.0, -15.0, 40.0, 10.0], DRAPE, DRAPE, F, F),
        'O' => shape(T_TOUCH, [45.0, 0.0, 60.0, 40.0], [45.0, 0.0, 60.0, 40.0], [45.0, 0.0, 60.0, 40.0], [45.0, 0.0, 60.0, 40.0]),
        'P' => shape(T_BETWEEN, spread(E, 8.0), [40.0, -4.0, 5.0, 2.0], F, F),
        'Q' => shape(T_PARALLEL, E, F, F, F),
        'R' => shape(T_ACROSS, spread(E, -6.0), spread(E, 8.0), F, F),
        'S' => shape(T_FRONT, F, F, F, F),
        'T' => shape(T_POKE, [75.0, 0.0, 85.0, 45.0], F, F, F),
        'U' => shape(T_RING, spread(E, -2.0), spread(E, 3.0), F, F),
        'V' => shape(T_RING, spread(E, 12.0), spread(E, -6.0), F, F),
        'W' => shape(T_ACROSS, spread(E, 12.0), spread(E, 0.0), spread(E, -10.0), F),
        'X' => shape(T_FRONT, H, F, F, F),
        'Y' => shape([-5.0, 40.0, 0.0, 0.0], F, F, F, spread(E, -25.0)),
        _ => return None,
    };
    s.extra_rot_deg = match c.to_ascii_uppercase() {
        'G' | 'H' => [80.0, 0.0, 0.0],
        'P' => [20.0, 70.0, 0.0],
        'Q' => [10.0, 100.0, 0.0],
        'C' | 'O' => [0.0, 0.0, 55.0],
        _ => [0.0; 3],
    };
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::Side;
    use crate::hand::HandShape;

    #[test]
    fn every_name_and_letter_resolves_within_limits() {
        for n in SHAPE_NAMES {
            assert!(named_shape(n).is_some(), "{n}");
        }
        for l in LETTERS {
            let s = letter_shape(l).expect("letter");
            let mut p = HandPose::default();
            s.apply(&mut p);
            assert_eq!(p.fingers, s.angles(), "letter {l} is inside the joint limits");
        }
        assert!(letter_shape('J').is_none() && letter_shape('Z').is_none());
    }

    #[test]
    fn extended_flags_follow_the_shape() {
        let ext = |name: &str| {
            let mut p = HandPose::default();
            named_shape(name).expect("shape").apply(&mut p);
            p.geometry(&HandShape::default(), Side::Right).extended
        };
        assert_eq!(ext("open"), [true; 5]);
        assert_eq!(ext("fist"), [false; 5]);
        assert_eq!(ext("point"), [false, true, false, false, false]);
        assert_eq!(ext("cursor"), [true, true, false, false, false]);
        assert_eq!(ext("three"), [false, true, true, true, false]);
        assert_eq!(ext("Y"), [true, false, false, false, true]);
    }

    /// Where a letter's thumb tip lies (hand-model-facts.md §4), in the hand frame.
    #[derive(Debug, Clone, Copy)]
    enum Thumb {
        /// Beside the index, not in front of the fingers (A).
        BesideIndex,
        /// Pointing along the index (G, H, Q).
        AlongIndex,
        /// Out sideways, extended (L, Y).
        Out,
        /// In front of the folded fingers, between the MCPs of two neighbours (1 = index
        /// and middle, 2 = middle and ring, 3 = ring and little).
        Between(usize),
        /// In front of the folded fingers, anywhere across them (S, I, X, E, K, P, D, F, O).
        InFront,
        /// Folded across the palm, behind the extended fingers' plane (B, R, U, V, W).
        AcrossPalm,
        /// Opposite the curved fingers (C).
        Opposite,
    }

    /// Each letter keeps what defines it: which fingers are extended (the chart's E codes) and
    /// where the thumb is.
    #[test]
    fn every_letter_keeps_its_extended_fingers_and_its_thumb() {
        use crate::hand::Joint;
        use Thumb::*;
        let table: [(char, [bool; 4], Thumb); 24] = [
            ('A', [false; 4], BesideIndex),
            ('B', [true; 4], AcrossPalm),
            ('C', [false; 4], Opposite),
            ('D', [true, false, false, false], InFront),
            ('E', [false; 4], InFront),
            ('F', [false, true, true, true], InFront),
            ('G', [true, false, false, false], AlongIndex),
            ('H', [true, true, false, false], AlongIndex),
            ('I', [false, false, false, true], InFront),
            ('K', [true, true, false, false], Between(1)),
            ('L', [true, false, false, false], Out),
            ('M', [false; 4], Between(3)),
            ('N', [false; 4], Between(2)),
            ('O', [false; 4], InFront),
            ('P', [true, true, false, false], Between(1)),
            ('Q', [true, false, false, false], AlongIndex),
            ('R', [true, true, false, false], AcrossPalm),
            ('S', [false; 4], InFront),
            ('T', [false; 4], Between(1)),
            ('U', [true, true, false, false], AcrossPalm),
            ('V', [true, true, false, false], AcrossPalm),
            ('W', [true, true, true, false], AcrossPalm),
            ('X', [false; 4], InFront),
            ('Y', [false, false, false, true], Out),
        ];
        for (c, fingers, thumb) in table {
            let mut p = HandPose { orientation: nalgebra::UnitQuaternion::identity(), ..Default::default() };
            p.wrist_mm = nalgebra::Vector3::zeros();
            letter_shape(c).expect("letter").apply(&mut p);
            let g = p.geometry(&HandShape::default(), Side::Right);
            assert_eq!(&g.extended[1..], &fingers[..], "{c}: extended fingers");
            let at = |j: Joint| g.joints[j.index()];
            let tip = at(Joint::ThumbTip);
            let mcp = [Joint::IndexMcp, Joint::MiddleMcp, Joint::RingMcp, Joint::LittleMcp].map(|j| at(j).x);
            // The folded fingers' front: their PIP knuckles, or the palm where they stand.
            let front =
                [Joint::IndexPip, Joint::MiddlePip, Joint::RingPip, Joint::LittlePip].map(|j| at(j).z).into_iter().fold(0.0, f32::max);
            let ok = match thumb {
                BesideIndex => tip.x > mcp[0] && tip.z < 20.0 && !g.extended[0],
                AlongIndex => tip.x > mcp[0] && tip.x < mcp[0] + 30.0 && tip.y > 100.0 && tip.z < 25.0,
                Out => g.extended[0] && tip.x > mcp[0] + 40.0,
                Between(k) => tip.x < mcp[k - 1] && tip.x > mcp[k] && tip.z > 0.6 * front,
                InFront => tip.x < mcp[0] + 10.0 && tip.x > mcp[3] - 10.0 && tip.z > 20.0,
                AcrossPalm => tip.x < mcp[0] && tip.z > 20.0 && !g.extended[0],
                Opposite => tip.x > mcp[1] && tip.z > 20.0,
            };
            assert!(
                ok,
                "{c}: thumb {thumb:?} expected, tip at ({:.0}, {:.0}, {:.0}), MCPs x {mcp:?}, front z {front:.0}",
                tip.x, tip.y, tip.z
            );
        }
    }
}

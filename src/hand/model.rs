//! Hand proportions and bodies.
//!
//! Sources (`shared/reference/hand-model-facts.md`): hand length HL and breadth HB from
//! ANSUR II (male 193.3/88.3 mm, female 181.1/78.2 mm; the default is their mean), segment
//! lengths (× HL) and joint positions (× HL axially, × HB across) from Buchholz, Armstrong &
//! Goldstein 1992 tables 4 and 5, segment thickness (× HB) from the Sancho-Bru model, with
//! finger metacarpals 1.2 × the proximal value. The thumb metacarpal uses 0.30 × HB rather
//! than the listed 0.438 (which measures the thenar eminence, not a capsule's diameter).

use serde::{Deserialize, Serialize};

/// Proportions of one hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HandShape {
    /// Hand length, wrist crease to middle fingertip, before `scale` (mm).
    pub hand_length_mm: f32,
    /// Hand breadth across the MCPs of index to little, before `scale` (mm).
    pub hand_breadth_mm: f32,
    /// Overall scale: 1.0 an average adult, ~0.6 a five-year-old, ~1.1 a large adult.
    pub scale: f32,
    /// Per-digit length factors (thumb to little).
    pub finger_length: [f32; 5],
    /// Per-digit width factors (thumb to little).
    pub finger_width: [f32; 5],
    /// Forearm length as a multiple of hand length (ANSUR II: ≈1.45).
    pub forearm_length: f32,
}

impl Default for HandShape {
    fn default() -> Self {
        HandShape {
            hand_length_mm: 187.2,
            hand_breadth_mm: 83.25,
            scale: 1.0,
            finger_length: [1.0; 5],
            finger_width: [1.0; 5],
            forearm_length: 1.45,
        }
    }
}

/// Buchholz table 4: segment lengths × HL, thumb (metacarpal, proximal, distal→tip) and
/// fingers (proximal, middle, distal→tip).
pub const SEGMENT_LENGTH: [[f32; 3]; 5] =
    [[0.251, 0.196, 0.158], [0.245, 0.143, 0.097], [0.266, 0.170, 0.108], [0.244, 0.165, 0.107], [0.204, 0.117, 0.093]];

/// Buchholz table 5: base joint (thumb CMC, finger MCPs) as (axial × HL, radial × HB).
pub const BASE_JOINT: [[f32; 2]; 5] = [[0.073, 0.196], [0.447, 0.251], [0.446, 0.0], [0.409, -0.206], [0.368, -0.402]];

/// Sancho-Bru thickness × HB per segment (thumb: metacarpal, proximal, distal).
pub const THICKNESS: [[f32; 3]; 5] =
    [[0.30, 0.229, 0.212], [0.229, 0.198, 0.176], [0.216, 0.197, 0.180], [0.203, 0.182, 0.168], [0.183, 0.165, 0.149]];

/// Number of rigid bodies: palm, 15 phalanges, forearm.
pub const BODY_COUNT: usize = 17;

/// A body of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    Palm,
    /// Segment `seg` (0 proximal … 2 distal; thumb 0 = metacarpal) of digit `finger`.
    Phalanx {
        finger: u8,
        seg: u8,
    },
    Forearm,
}

impl Body {
    /// Index 0..17: palm, thumb (3), index (3), …, little (3), forearm.
    pub fn index(self) -> usize {
        match self {
            Body::Palm => 0,
            Body::Phalanx { finger, seg } => 1 + 3 * finger as usize + seg as usize,
            Body::Forearm => 16,
        }
    }
}

/// A capsule: the segment `a`–`b` swept by a sphere of `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: nalgebra::Vector3<f32>,
    pub b: nalgebra::Vector3<f32>,
    pub radius: f32,
    /// Spec part label (1 forearm, 2 palm, 3..17 digits).
    pub part: u8,
}

impl HandShape {
    pub fn hl(&self) -> f32 {
        self.hand_length_mm * self.scale
    }
    pub fn hb(&self) -> f32 {
        self.hand_breadth_mm * self.scale
    }
    /// Length of segment `s` of digit `f` in mm.
    pub fn segment_length(&self, f: usize, s: usize) -> f32 {
        SEGMENT_LENGTH[f][s] * self.hl() * self.finger_length[f]
    }
    /// Capsule radius of segment `s` of digit `f` in mm.
    pub fn segment_radius(&self, f: usize, s: usize) -> f32 {
        0.5 * THICKNESS[f][s] * self.hb() * self.finger_width[f]
    }
    /// Radius of a finger's metacarpal capsule inside the palm (1.2 × proximal).
    pub fn metacarpal_radius(&self, f: usize) -> f32 {
        1.2 * self.segment_radius(f, 0) / self.finger_width[f]
    }
    pub fn forearm_radius(&self) -> f32 {
        0.30 * self.hb()
    }
    pub fn forearm_length_mm(&self) -> f32 {
        self.forearm_length * self.hl()
    }
    /// A child's hand at about `age` years (Snyder 1977 medians: HL 102 mm at 2, 118 at 4,
    /// 129 at 6, relative to the adult default), clamped to 2..=18 years.
    pub fn child(age: f32) -> Self {
        let age = age.clamp(2.0, 18.0);
        let hl = if age <= 6.0 { 102.0 + (age - 2.0) * (129.0 - 102.0) / 4.0 } else { 129.0 + (age - 6.0) * (187.2 - 129.0) / 12.0 };
        HandShape { scale: hl / 187.2, ..Default::default() }
    }

    /// Check the shape's values.
    pub fn validate(&self) -> Result<(), String> {
        let all = [self.hand_length_mm, self.hand_breadth_mm, self.scale, self.forearm_length]
            .into_iter()
            .chain(self.finger_length)
            .chain(self.finger_width);
        for v in all {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("hand shape values must be positive, found {v}"));
            }
        }
        if !(0.3..=2.0).contains(&self.scale) {
            return Err(format!("hand scale {} is outside 0.3..2.0", self.scale));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_proportions_match_the_surveys() {
        let h = HandShape::default();
        // Wrist to middle fingertip along the straight middle finger: MCP axial + phalanges.
        let middle = BASE_JOINT[2][0] * h.hl() + (0..3).map(|s| h.segment_length(2, s)).sum::<f32>();
        assert!((middle - h.hl()).abs() < 0.05 * h.hl(), "middle finger reaches {middle} for HL {}", h.hl());
        // Index proximal radius ≈ 20 mm thick / 2 at HB 88 → ~9.5 mm at HB 83.
        assert!((h.segment_radius(1, 0) - 9.53).abs() < 0.1);
        let kid = HandShape::child(4.0);
        assert!((kid.hl() - 115.5).abs() < 1.0);
    }
}

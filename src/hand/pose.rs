//! Pose and forward kinematics.
//!
//! Joint angles, per digit (radians):
//! - thumb: `[cmc_flex, cmc_abd, mcp_flex, ip_flex]`;
//! - fingers: `[mcp_flex, mcp_abd, pip_flex, dip_flex]`.
//!
//! Flexion curls towards the palm (+z of the hand frame); abduction is positive towards the
//! thumb side (for the thumb, away from the index). A digit is `extended` when it is nearly
//! straight and its tip stands clear of the palm (see `geometry_into`). [`LIMITS`] holds the
//! anatomical ranges; [`HandPose::clamp_to_limits`] enforces them. Forward kinematics walks
//! the skeleton's joint table and emits the capsules of its capsule table
//! ([`super::skeleton`]), so the renderer, the labels and the model fit share one skeleton.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::model::{Capsule, HandShape, BASE_JOINT};
pub use super::skeleton::LIMITS;
use super::skeleton::{Axis, CapsuleDef, Finger, FingerJoints, Joint, Place, Rest, BODIES, CAPSULES, FINGERS, JOINTS};
use super::{Body, JOINT_COUNT};
use crate::depth::Side;

const DEG: f32 = std::f32::consts::PI / 180.0;

/// A hand's pose: where it is, how it is turned, and its joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandPose {
    /// Wrist joint, mm, camera frame.
    pub wrist_mm: Vector3<f32>,
    /// `camera_from_hand`.
    pub orientation: UnitQuaternion<f32>,
    /// Joint angles (radians), see the module doc.
    pub fingers: [[f32; 4]; 5],
    /// Forearm direction in the hand frame: pitch (+ towards the back of the hand) and yaw
    /// (+ towards the thumb) from straight down the -y axis (radians).
    pub forearm_pitch: f32,
    pub forearm_yaw: f32,
}

impl Default for HandPose {
    fn default() -> Self {
        HandPose {
            wrist_mm: Vector3::new(0.0, 0.0, 500.0),
            orientation: facing_camera(),
            fingers: [[0.0; 4]; 5],
            forearm_pitch: 40.0 * DEG,
            forearm_yaw: 0.0,
        }
    }
}

/// The neutral orientation: palm towards the camera, fingers up (hand +y = camera -y,
/// hand +z = camera -z), thumb of a right hand on the image's right (+x, the user's left).
pub fn facing_camera() -> UnitQuaternion<f32> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::PI)
}

/// `facing_camera` turned by roll (about the camera's z, + turns the fingers from up towards
/// image +x), pitch (about the camera's x, + tips the fingers away from the camera) and
/// yaw (about the camera's y), all in degrees.
pub fn orientation_from_degrees(roll: f32, pitch: f32, yaw: f32) -> UnitQuaternion<f32> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll * DEG);
    let p = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch * DEG);
    let y = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw * DEG);
    r * p * y * facing_camera()
}

/// Everything forward kinematics produces, in the camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HandGeometry {
    /// The 21 joints of the spec's order (tips on the surface, others at joint centres).
    pub joints: [Vector3<f32>; 21],
    /// Capsules to render: palm pieces, 15 phalanges, forearm.
    pub capsules: Vec<Capsule>,
    /// Which body each capsule belongs to.
    pub bodies: Vec<Body>,
    /// `extended[f]`: the digit is stretched out, its tip an extremity of the hand.
    pub extended: [bool; 5],
    /// Palm centre (mean of the wrist and the four MCPs, lifted to the palm surface).
    pub palm_centre: Vector3<f32>,
    /// The elbow end of the forearm.
    pub elbow: Vector3<f32>,
}

fn rx(a: f32) -> Rotation3<f32> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a)
}
fn rz(a: f32) -> Rotation3<f32> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a)
}
fn ry(a: f32) -> Rotation3<f32> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a)
}

impl HandPose {
    /// Clamp every joint angle to [`LIMITS`]; non-finite angles become 0.
    pub fn clamp_to_limits(&mut self) {
        for f in 0..5 {
            for k in 0..4 {
                let [lo, hi] = LIMITS[f][k];
                let a = self.fingers[f][k];
                self.fingers[f][k] = if a.is_finite() { a.clamp(lo * DEG, hi * DEG) } else { 0.0 };
            }
        }
    }

    /// Forward kinematics for `shape` and `side`.
    pub fn geometry(&self, shape: &HandShape, side: Side) -> HandGeometry {
        let mut g = HandGeometry {
            joints: [Vector3::zeros(); 21],
            capsules: Vec::with_capacity(21),
            bodies: Vec::with_capacity(21),
            extended: [false; 5],
            palm_centre: Vector3::zeros(),
            elbow: Vector3::zeros(),
        };
        self.geometry_into(shape, side, &mut g);
        g
    }

    /// Forward kinematics into a reused `HandGeometry`.
    pub fn geometry_into(&self, shape: &HandShape, side: Side, g: &mut HandGeometry) {
        let hl = shape.hl();
        let mirror = if side == Side::Left { -1.0 } else { 1.0 };
        let to_cam = |p: Vector3<f32>| self.wrist_mm + self.orientation * Vector3::new(mirror * p.x, p.y, p.z);
        let (local, frames) = self.joint_frames(shape);
        let fdir = rx(self.forearm_pitch) * rz(-self.forearm_yaw) * -Vector3::y();
        let fa = Vector3::new(0.0, 0.02 * hl, 0.0);
        let fb = fa + fdir * shape.forearm_length_mm();
        g.capsules.clear();
        g.bodies.clear();
        for c in CAPSULES {
            let (a, b, radius) = capsule(c, shape, &local, &frames, (fa, fb));
            g.capsules.push(Capsule { a: to_cam(a), b: to_cam(b), radius, part: BODIES[c.body().index()].part });
            g.bodies.push(c.body());
        }
        // Extended: the digit is nearly straight (its tip at least 88% of its length from its
        // base joint, 85% for the thumb from the CMC) and its tip stands clear of the palm
        // centre (0.40 hand lengths): then the tip is an extremity of the hand surface.
        let [w, i, m, r, l] = [Joint::Wrist, Joint::IndexMcp, Joint::MiddleMcp, Joint::RingMcp, Joint::LittleMcp].map(|j| local[j.index()]);
        let palm_local = (w + i + m + r + l) / 5.0;
        for f in FINGERS {
            let [base, .., tip] = f.joints().map(|j| local[j.index()]);
            let length: f32 = (0..3).map(|s| shape.segment_length(f.index(), s)).sum();
            let straight = (tip - base).norm() / length.max(1e-3);
            let clear = (tip - palm_local).norm();
            g.extended[f.index()] = straight >= if f == Finger::Thumb { 0.85 } else { 0.88 } && clear > 0.40 * hl;
        }
        for (j, p) in local.iter().enumerate() {
            g.joints[j] = to_cam(*p);
        }
        let palm_surface = palm_local + Vector3::new(0.0, 0.0, 0.8 * shape.metacarpal_radius(2));
        g.palm_centre = to_cam(palm_surface);
        g.elbow = to_cam(fb);
    }

    /// Every joint's position and frame in the hand frame, walking the joint table from the
    /// wrist out: a joint's frame is its rest frame turned by its degrees of freedom in order.
    fn joint_frames(&self, shape: &HandShape) -> ([Vector3<f32>; JOINT_COUNT], [Rotation3<f32>; JOINT_COUNT]) {
        let (hl, hb) = (shape.hl(), shape.hb());
        let mut local = [Vector3::zeros(); JOINT_COUNT];
        let mut frames = [Rotation3::identity(); JOINT_COUNT];
        for d in &JOINTS {
            let parent = d.parent.map_or(0, |p| p.index());
            let pos = match d.place {
                Place::Origin => Vector3::zeros(),
                Place::Base(f) => {
                    let [ax, rad] = BASE_JOINT[f.index()];
                    let lift = if f == Finger::Thumb { 0.06 * hb } else { 0.0 };
                    Vector3::new(rad * hb, ax * hl, lift)
                }
                Place::Along(f, s) => local[parent] + frames[parent] * Vector3::y() * shape.segment_length(f.index(), s as usize),
            };
            let mut frame = match d.rest {
                Rest::Parent => frames[parent],
                Rest::Splay(deg) => rz(-deg * DEG),
                Rest::Thumb { out, pronation } => rz(-out * DEG) * ry(pronation * DEG),
            };
            for dof in d.dofs {
                let a = self.fingers[dof.finger.index()][dof.angle];
                frame *= match dof.axis {
                    Axis::Flex => rx(a),
                    Axis::Abduct => rz(-a),
                };
            }
            local[d.joint.index()] = pos;
            frames[d.joint.index()] = frame;
        }
        (local, frames)
    }
}

/// A capsule's ends and radius in the hand frame; the forearm's ends are given.
fn capsule(
    c: CapsuleDef,
    shape: &HandShape,
    local: &[Vector3<f32>; JOINT_COUNT],
    frames: &[Rotation3<f32>; JOINT_COUNT],
    forearm: (Vector3<f32>, Vector3<f32>),
) -> (Vector3<f32>, Vector3<f32>, f32) {
    let (hl, hb) = (shape.hl(), shape.hb());
    match c {
        CapsuleDef::Phalanx(f, s) => {
            let (f, s) = (f.index(), s as usize);
            let j = FINGERS[f].joints()[s].index();
            let dir = frames[j] * Vector3::y();
            let (len, r) = (shape.segment_length(f, s), shape.segment_radius(f, s));
            let q = local[j + 1];
            // The tip joint is the surface's extreme point: the distal capsule ends its radius
            // short of it.
            let end = if s == 2 { q - dir * r.min(0.9 * len) } else { q };
            (local[j], end, r)
        }
        CapsuleDef::Metacarpal(f) => {
            let rad = BASE_JOINT[f.index()][1];
            (Vector3::new(0.45 * rad * hb, 0.12 * hl, 0.0), local[f.joints()[0].index()], shape.metacarpal_radius(f.index()))
        }
        CapsuleDef::Carpus => (Vector3::new(-0.20 * hb, 0.07 * hl, 0.0), Vector3::new(0.16 * hb, 0.07 * hl, 0.0), 0.16 * hb),
        CapsuleDef::Forearm => (forearm.0, forearm.1, shape.forearm_radius()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::part;

    #[test]
    fn open_hand_facing_camera_points_up_with_thumb_on_image_right() {
        let pose = HandPose::default();
        let g = pose.geometry(&HandShape::default(), Side::Right);
        let wrist = g.joints[Joint::Wrist.index()];
        let middle_tip = g.joints[Joint::MiddleTip.index()];
        assert!(middle_tip.y < wrist.y - 150.0, "fingers up: {middle_tip:?}");
        let thumb = Joint::ThumbTip.index();
        assert!(g.joints[thumb].x > wrist.x + 40.0, "right thumb on +x: {:?}", g.joints[thumb]);
        assert!(g.palm_centre.z < wrist.z, "palm surface faces the camera");
        assert_eq!(g.extended, [true; 5]);
        let left = pose.geometry(&HandShape::default(), Side::Left);
        assert!(left.joints[thumb].x < wrist.x - 40.0, "left thumb on -x");
        assert_eq!(g.capsules.len(), 21);
    }

    #[test]
    fn flexion_curls_towards_the_palm_and_limits_hold() {
        let mut pose = HandPose::default();
        pose.fingers[1] = [80.0 * DEG, 0.0, 100.0 * DEG, 60.0 * DEG];
        let g = pose.geometry(&HandShape::default(), Side::Right);
        let tip = g.joints[Joint::IndexTip.index()];
        assert!(tip.z < pose.wrist_mm.z, "curled index tip is on the palm side (towards the camera)");
        assert!(!g.extended[1] && g.extended[2]);
        pose.fingers[1] = [3.0, f32::NAN, -1.0, 9.0];
        pose.clamp_to_limits();
        assert_eq!(pose.fingers[1], [90.0 * DEG, 0.0, 0.0, 90.0 * DEG]);
    }

    #[test]
    fn tip_joint_is_the_capsule_extreme_point() {
        let g = HandPose::default().geometry(&HandShape::default(), Side::Right);
        for f in 0..5 {
            let c = g.capsules.iter().find(|c| c.part == part::digit(f, 2)).expect("distal");
            let dir = (c.b - c.a).normalize();
            let extreme = c.b + dir * c.radius;
            assert!((extreme - g.joints[FINGERS[f].tip().index()]).norm() < 1e-3);
        }
    }
}

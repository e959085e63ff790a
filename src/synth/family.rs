//! Scene families: randomised scenes of the kinds a real installation shows, each drawn
//! whole from a seed (`touchless synth --family NAME --seed S`, listed by `--list`).
//!
//! Every family draws hands with the blended surface, scales 0.7-1.3 with each finger's own
//! length and width (children 0.65-0.85), breadths 0.9-1.2 of the default against their
//! length, each hand's own way of making every shape (joint angles turned a few degrees),
//! hand distances across the sensor's working range (0.4-1.0 m time-of-flight,
//! 0.5-1.5 m Kinect), and a hand moving through named shapes and letters with turns about
//! the family's base orientation. They differ in where the arm comes from and what else is
//! in the scene. Families are named so that a learner can train on some and be measured on
//! others it never saw.

use rand::{Rng, SeedableRng};

use super::script::{HandTrack, Key, Prop, SceneOptions, Script, User, HOME_Y_MM, REACH_MM};
use super::sensor::{SensorKind, SensorModel};
use crate::depth::Side;
use crate::hand::{HandShape, LETTERS, SHAPE_NAMES};

/// Names and one-line descriptions, in the order `synth --list` prints them.
pub const FAMILIES: [(&str, &str); 13] = [
    ("arm-bottom", "one hand, its forearm entering from the bottom of the image, the body behind"),
    ("arm-side", "the forearm entering from the left or the right side of the image"),
    ("arm-top", "the hand hanging down, its forearm entering from the top of the image"),
    ("forearm-in-view", "the whole forearm in view, its elbow visible, the upper arm hidden or running to a shoulder"),
    ("seated", "a seated user, the hand over a table"),
    ("torso-near", "the torso 15-25 cm behind the hand"),
    ("torso-far", "the torso 50-90 cm behind the hand"),
    ("no-torso", "a hand and forearm with only a distant wall behind"),
    ("second-person", "a second person beside or behind the user"),
    ("clutter", "a cup, a chair back and a monitor edge round the hand"),
    ("children", "children's hands (scale 0.65-0.85)"),
    ("image-edges", "the hand near the image's left, right or top edge, its fingers reaching it"),
    ("letters", "the 24 static ASL letters, each signer's own variation"),
];

/// The families that are only ever measured: no forest is trained on them and no rule or
/// setting is chosen by looking at them, so their figures say how the tracker does on
/// scenes it was not made for. Each stands for a failure seen on independent data: an arm
/// from the top of the image, a forearm ending in view, a second person, clutter,
/// children's hands, and fingers at the image's edge. `docs/scene-families.md` keeps the
/// record.
pub const MEASURE_ONLY: [&str; 6] = ["arm-top", "forearm-in-view", "second-person", "clutter", "children", "image-edges"];

/// The smooth union the families draw hands with (mm): it joins fingers held together.
pub const BLEND_MM: f32 = 8.0;

/// How a family places the hand and what it puts round it.
struct Plan {
    /// Base (roll, pitch, yaw) of the hand, degrees, before each key's own turn.
    rot: [f32; 3],
    /// Forearm pitch range (degrees).
    forearm: (f32, f32),
    /// Forearm length as a multiple of hand length (1.45 an adult's; longer runs off the
    /// image).
    forearm_length: f32,
    /// Torso distance behind the hand (mm); `None` for no body.
    torso_gap: Option<f32>,
    scale: (f32, f32),
    /// Hold letters only, as a signer spells.
    letters: bool,
}

/// Build family `name`'s scene for `sensor` from `seed`; `None` for an unknown name.
pub fn family(name: &str, sensor: &SensorModel, seed: u64) -> Option<Script> {
    let (name, desc) = FAMILIES.iter().find(|(n, _)| *n == name)?;
    // The name is part of the seed, so no two families share a hand's motion.
    let salt = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ salt);
    let side_sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let mut plan = Plan {
        rot: [rng.random_range(-25.0..25.0), rng.random_range(-15.0..15.0), rng.random_range(-20.0..20.0)],
        forearm: (20.0, 55.0),
        forearm_length: 1.45,
        torso_gap: Some(rng.random_range(250.0..450.0)),
        scale: (0.7, 1.3),
        letters: false,
    };
    match *name {
        "arm-side" => {
            plan.rot[0] = side_sign * rng.random_range(60.0..100.0);
            (plan.forearm, plan.forearm_length, plan.torso_gap) = ((0.0, 30.0), 3.0, None);
        }
        "arm-top" => {
            plan.rot[0] = 180.0 + rng.random_range(-25.0..25.0);
            (plan.forearm, plan.forearm_length, plan.torso_gap) = ((0.0, 30.0), 3.0, None);
        }
        "forearm-in-view" => {
            plan.forearm = (5.0, 30.0);
            if rng.random::<bool>() {
                plan.torso_gap = None;
            }
        }
        "torso-near" => plan.torso_gap = Some(rng.random_range(150.0..250.0)),
        "torso-far" => plan.torso_gap = Some(rng.random_range(500.0..900.0)),
        "no-torso" => plan.torso_gap = None,
        "children" => plan.scale = (0.65, 0.85),
        "letters" => plan.letters = true,
        _ => {}
    }
    let (near, far) = match sensor.kind {
        SensorKind::Kinect => (500.0, 1500.0),
        _ => (400.0, 1000.0),
    };
    let depth = rng.random_range(near..far);
    let mut script = base_script(name, desc, &mut rng, &plan, depth, sensor);
    match *name {
        "forearm-in-view" => {
            // The hand high in the view, so that the forearm below it ends in the image.
            let lift = 0.35 * half_height(sensor, depth);
            for k in &mut script.hands[0].keys {
                k.pos[1] -= lift;
            }
        }
        "seated" => {
            let table = rng.random_range(150.0..300.0);
            script.scene.table_below_mm = table;
            // Wrists 60-120 mm over the table top.
            let y = table - HOME_Y_MM - rng.random_range(60.0..120.0);
            for k in &mut script.hands[0].keys {
                k.pos[1] = y + 0.2 * k.pos[1];
            }
        }
        "second-person" => {
            let x = side_sign * rng.random_range(400.0..700.0);
            let z = script.users[0].depth_mm.unwrap_or(sensor.body_depth_mm) + rng.random_range(-150.0..600.0);
            script.users.push(User { x_mm: x, depth_mm: Some(z) });
        }
        "clutter" => script.props = clutter(&mut rng, depth, sensor),
        "image-edges" => {
            // The palm 85-100% of the way to the left or right edge (the hand cut by
            // it), or lifted until the fingers reach the top edge.
            let (hx, hy) = ((sensor.width as f64 / 2.0 / sensor.intrinsics.fx) as f32 * depth, half_height(sensor, depth));
            let edge = rng.random_range(0..3);
            for k in &mut script.hands[0].keys {
                match edge {
                    0 => k.pos[0] = -rng.random_range(0.85..1.0) * hx,
                    1 => k.pos[0] = rng.random_range(0.85..1.0) * hx,
                    _ => k.pos[1] -= rng.random_range(0.7..0.95) * hy,
                }
            }
        }
        _ => {}
    }
    Some(script)
}

fn half_height(sensor: &SensorModel, depth: f32) -> f32 {
    (sensor.height as f64 / 2.0 / sensor.intrinsics.fy) as f32 * depth
}

/// One hand moving through shapes (or holding letters) for about four seconds.
fn base_script(name: &str, desc: &str, rng: &mut impl Rng, plan: &Plan, depth: f32, sensor: &SensorModel) -> Script {
    let mut shape = HandShape { scale: rng.random_range(plan.scale.0..plan.scale.1), ..Default::default() };
    shape.hand_breadth_mm *= rng.random_range(0.9..1.2);
    shape.forearm_length = plan.forearm_length;
    for f in 0..5 {
        shape.finger_length[f] = rng.random_range(0.92..1.08);
        shape.finger_width[f] = rng.random_range(0.92..1.08);
    }
    // The hand's wrist at `depth`: the home lies REACH_MM in front of the body.
    let gap = plan.torso_gap.unwrap_or(REACH_MM);
    let user = User { x_mm: 0.0, depth_mm: Some(depth + gap) };
    let z = REACH_MM - gap;
    let (hx, hy) = ((sensor.width as f64 / 2.0 / sensor.intrinsics.fx) as f32 * depth, half_height(sensor, depth));
    let mut keys = Vec::new();
    let mut t = 0.0;
    let steps = if plan.letters { 6 } else { 5 };
    for _ in 0..steps {
        let shape_name = if plan.letters || rng.random::<f32>() < 0.4 {
            LETTERS[rng.random_range(0..LETTERS.len())].to_string()
        } else {
            SHAPE_NAMES[rng.random_range(0..SHAPE_NAMES.len())].to_string()
        };
        let pos = [rng.random_range(-0.3..0.3) * hx, rng.random_range(-0.2..0.25) * hy, z + rng.random_range(-40.0..40.0)];
        let rot = [
            plan.rot[0] + rng.random_range(-15.0..15.0),
            plan.rot[1] + rng.random_range(-15.0..15.0),
            plan.rot[2] + rng.random_range(-15.0..15.0),
        ];
        let forearm_pitch = rng.random_range(plan.forearm.0..plan.forearm.1);
        let hold = if plan.letters { rng.random_range(450.0..700.0) } else { rng.random_range(150.0..400.0) };
        for dt in [0.0, hold] {
            keys.push(Key { forearm_pitch, ..Key::new(t + dt, pos, rot, &shape_name) });
        }
        t += hold + rng.random_range(250.0..450.0);
    }
    let side = if rng.random::<bool>() { Side::Right } else { Side::Left };
    Script {
        name: format!("family-{name}"),
        description: desc.into(),
        duration_ms: t,
        fps: 30.0,
        users: vec![user],
        hands: vec![HandTrack { id: 0, side, user: 0, shape, jitter_mm: 1.0, style_deg: style(rng), keys }],
        gestures: None,
        scene: SceneOptions {
            body: plan.torso_gap.is_some(),
            wall_behind_mm: rng.random_range(600.0..1800.0),
            blend_mm: BLEND_MM,
            ..Default::default()
        },
        props: Vec::new(),
    }
}

/// A signer's own way of making every shape: each finger spread up to 6 degrees either way
/// and flexed up to 8 at each joint, the thumb's joints up to 8.
fn style(rng: &mut impl Rng) -> [[f32; 4]; 5] {
    std::array::from_fn(|f| {
        std::array::from_fn(|k| {
            let range = if f > 0 && k == 1 { 6.0 } else { 8.0 };
            rng.random_range(-range..range)
        })
    })
}

/// A cup beside the hand, a chair back below it and a monitor's edge at the image's side.
fn clutter(rng: &mut impl Rng, depth: f32, sensor: &SensorModel) -> Vec<Prop> {
    let hx = (sensor.width as f64 / 2.0 / sensor.intrinsics.fx) as f32 * depth;
    let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let cup_x = side * rng.random_range(0.35..0.7) * hx;
    let cup_z = depth + rng.random_range(50.0..300.0);
    let cup_y = HOME_Y_MM + rng.random_range(60.0..160.0);
    let chair_z = depth + rng.random_range(150.0..400.0);
    let chair_y = HOME_Y_MM + rng.random_range(180.0..300.0);
    let monitor_x = -side * rng.random_range(0.6..0.95) * hx;
    let monitor_z = depth + rng.random_range(0.0..350.0);
    vec![
        Prop { a: [cup_x, cup_y, cup_z], b: [cup_x, cup_y + 90.0, cup_z], radius: 38.0 },
        Prop { a: [-250.0, chair_y, chair_z], b: [250.0, chair_y, chair_z], radius: 22.0 },
        Prop { a: [monitor_x, -400.0, monitor_z], b: [monitor_x, 250.0, monitor_z], radius: 14.0 },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Synth;

    #[test]
    fn every_family_renders_a_hand_with_labels_and_repeats_from_its_seed() {
        for kind in [SensorKind::Tof, SensorKind::Kinect] {
            let sensor = SensorModel::new(kind);
            for (name, _) in FAMILIES {
                let a = family(name, &sensor, 3).expect("family");
                assert_eq!(a, family(name, &sensor, 3).expect("family"), "{name}: the same seed, the same scene");
                assert_ne!(a, family(name, &sensor, 4).expect("family"), "{name}: another seed, another scene");
                let mut s = Synth::new(a, sensor, 3).expect("synth");
                let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
                let mut hand_px = 0;
                for i in (0..s.frames()).step_by(10) {
                    let truth = s.render_frame(i, &mut d, &mut l, &mut p);
                    assert!(truth.hands.len() <= 1);
                    hand_px += l.iter().filter(|&&x| (2..=17).contains(&x)).count();
                }
                assert!(hand_px > 300, "{name} {kind:?}: {hand_px} hand pixels");
            }
        }
    }

    #[test]
    fn families_differ_where_their_names_say() {
        let sensor = SensorModel::new(SensorKind::Kinect);
        for seed in 0..8 {
            let f = |n: &str| family(n, &sensor, seed).expect("family");
            assert!(!f("no-torso").scene.body && f("torso-far").scene.body);
            // The body lies REACH_MM - z behind a wrist at home depth + z (keys move ±40 mm).
            let gap = |s: &Script| REACH_MM - s.hands[0].keys[0].pos[2];
            assert!(gap(&f("torso-near")) < 290.0 && gap(&f("torso-far")) > 460.0);
            assert!(f("seated").scene.table_below_mm > 0.0);
            assert_eq!(f("second-person").users.len(), 2);
            assert_eq!(f("clutter").props.len(), 3);
            assert!(f("children").hands[0].shape.scale < 0.86);
            assert!(f("letters").hands[0].keys.iter().all(|k| k.shape.len() == 1));
            let roll = f("arm-side").hands[0].keys[0].rot[0].abs();
            assert!((40.0..=120.0).contains(&roll), "arm-side roll {roll}");
            // Near a side edge (the Kinect's half-width is at least 270 mm at 0.5 m) or lifted
            // to the top one.
            let keys = f("image-edges").hands[0].keys.clone();
            assert!(keys.iter().all(|k| k.pos[0].abs() > 150.0) || keys.iter().all(|k| k.pos[1] < -80.0), "{keys:?}");
        }
    }
}

//! The synthetic renderer: scripted hand motion → depth frames, part labels and exact
//! ground truth.
//!
//! Stages per frame: [`script`] (keyframes → poses) → [`crate::hand`] (forward kinematics →
//! capsules and joints) → scene (hands, forearms, the users' bodies, wall, table) →
//! [`render`] (exact ray casting) → [`sensor`] (noise, quantisation, shadows, holes) →
//! truth (joints, extended and visible tips, letters).
//! Cost: dominated by ray tests over the primitives' screen bounds; a 320x240 frame with one
//! hand renders in well under 5 ms on one core (`cargo bench --bench synth`).

pub mod family;
pub mod library;
pub mod render;
pub mod script;
pub mod sensor;

use nalgebra::Vector3;
use rand::SeedableRng;

use crate::depth::{FrameTruth, HandTruth, SequenceMeta};
use crate::hand::{FingerJoints, HandGeometry, HandPose, FINGERS};
use render::{ray_hit, Prim, Renderer, Scene, Table, NO_HAND};
use script::{Resolved, Script, HOME_Y_MM, REACH_MM};
use sensor::SensorModel;

/// Renders a resolved script frame by frame.
pub struct Synth {
    pub sensor: SensorModel,
    pub script: Resolved,
    pub renderer: Renderer,
    scene: Scene,
    geometry: Vec<HandGeometry>,
    rng: rand_pcg::Pcg64Mcg,
    sensor_scratch: sensor::SensorScratch,
    /// Mirror every frame left to right, as OpenNI delivers depth by default: the image's
    /// columns reversed and the truth's joints moved with them.
    pub mirror: bool,
}

impl Synth {
    pub fn new(script: Script, sensor: SensorModel, seed: u64) -> Result<Self, String> {
        let script = script.resolve()?;
        let renderer = Renderer::new(sensor.width, sensor.height, sensor.intrinsics);
        Ok(Synth {
            sensor,
            script,
            renderer,
            scene: Scene::default(),
            geometry: Vec::new(),
            rng: rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0xde97),
            sensor_scratch: Default::default(),
            mirror: false,
        })
    }

    pub fn frames(&self) -> usize {
        self.script.script.frames()
    }

    pub fn meta(&self) -> SequenceMeta {
        let mut m = SequenceMeta::new(
            self.sensor.width,
            self.sensor.height,
            self.sensor.intrinsics,
            1.0,
            self.script.script.fps,
            self.sensor.description(),
        );
        m.frames = self.frames() as u64;
        m.range_mm = Some([self.sensor.range_mm.0, self.sensor.range_mm.1]);
        m
    }

    pub fn time_ms(&self, i: usize) -> f64 {
        i as f64 * 1000.0 / self.script.script.fps
    }

    fn body_depth(&self, user: usize) -> f32 {
        self.script.script.users.get(user).and_then(|u| u.depth_mm).unwrap_or(self.sensor.body_depth_mm)
            + self.script.script.scene.body_offset_mm
    }

    fn user_x(&self, user: usize) -> f32 {
        self.script.script.users.get(user).map_or(0.0, |u| u.x_mm)
    }

    /// Where user `u`'s hand positions are measured from.
    pub fn home(&self, user: usize) -> Vector3<f32> {
        Vector3::new(self.user_x(user), HOME_Y_MM, self.body_depth(user) - REACH_MM)
    }

    /// Build the scene at `t_ms` (also fills `self.geometry`); returns which script hands
    /// are present, with their letters.
    fn build_scene(&mut self, t_ms: f64, present: &mut Vec<(usize, Option<char>)>) {
        self.scene.clear();
        present.clear();
        let s = &self.script.script;
        let users = s.users.len().max(1);
        let opts = s.scene;
        let mut deepest = 0.0f32;
        for u in 0..users {
            let z = self.body_depth(u);
            deepest = deepest.max(z);
            if opts.body {
                let x = self.user_x(u);
                let body =
                    |a: [f32; 3], b: [f32; 3], r: f32| Prim { a: Vector3::from(a), b: Vector3::from(b), radius: r, part: 0, hand: NO_HAND };
                // Torso (chest surface ~ 100 mm in front of the spine), shoulders, head.
                self.scene.prims.push(body([x, 250.0, z + 60.0], [x, -80.0, z + 60.0], 160.0));
                self.scene.prims.push(body([x - 170.0, -150.0, z + 40.0], [x + 170.0, -150.0, z + 40.0], 65.0));
                self.scene.prims.push(body([x, -420.0, z + 40.0], [x, -420.0, z + 40.0], 95.0));
            }
        }
        self.scene.blend_mm = opts.blend_mm;
        for p in &s.props {
            self.scene.prims.push(Prim { a: Vector3::from(p.a), b: Vector3::from(p.b), radius: p.radius, part: 0, hand: NO_HAND });
        }
        if opts.wall_behind_mm > 0.0 {
            self.scene.wall_z_mm = Some(deepest + opts.wall_behind_mm);
        }
        if opts.table_below_mm > 0.0 {
            self.scene.table =
                Some(Table { y_mm: opts.table_below_mm, z_range_mm: (deepest - 700.0, deepest - 50.0), x_range_mm: (-900.0, 900.0) });
        }
        let nh = self.script.script.hands.len();
        self.geometry.resize_with(nh, || HandPose::default().geometry(&Default::default(), crate::depth::Side::Right));
        for h in 0..nh {
            let Some(at) = self.script.hand_at(h, t_ms) else { continue };
            let track = &self.script.script.hands[h];
            let home = self.home(track.user);
            let mut pose = at.pose;
            pose.wrist_mm += home;
            pose.geometry_into(&track.shape, track.side, &mut self.geometry[h]);
            let g = &self.geometry[h];
            for c in &g.capsules {
                self.scene.prims.push(Prim { a: c.a, b: c.b, radius: c.radius, part: c.part, hand: h as u8 });
            }
            if opts.body {
                // Upper arm from the elbow to the shoulder on the hand's side (the user faces
                // the camera, so the right shoulder is at the image's -x).
                let sx = if track.side == crate::depth::Side::Right { -170.0 } else { 170.0 };
                let z = self.body_depth(track.user);
                let shoulder = Vector3::new(self.user_x(track.user) + sx, -150.0, z + 40.0);
                self.scene.prims.push(Prim {
                    a: g.elbow,
                    b: shoulder,
                    radius: 0.9 * track.shape.forearm_radius() + 8.0,
                    part: 0,
                    hand: NO_HAND,
                });
            }
            present.push((h, at.letter));
        }
    }

    /// Render frame `i`: sensor depth (mm, row-major) and part labels into the caller's
    /// buffers, and its ground truth.
    pub fn render_frame(
        &mut self,
        i: usize,
        depth: &mut Vec<u16>,
        labels: &mut Vec<u8>,
        present: &mut Vec<(usize, Option<char>)>,
    ) -> FrameTruth {
        let t = self.time_ms(i);
        self.build_scene(t, present);
        self.renderer.render(&self.scene);
        self.sensor.apply(&self.renderer, &self.scene.prims, &mut self.rng, &mut self.sensor_scratch, depth, labels);
        if self.mirror {
            let w = self.sensor.width as usize;
            depth.chunks_exact_mut(w).for_each(|row| row.reverse());
            labels.chunks_exact_mut(w).for_each(|row| row.reverse());
        }
        let mut hands = Vec::with_capacity(present.len());
        for &(h, letter) in present.iter() {
            let track = &self.script.script.hands[h];
            let g = &self.geometry[h];
            let mut visible = [false; 5];
            for f in FINGERS {
                visible[f.index()] = self.tip_visible(h, f.index(), g.joints[f.tip().index()]);
            }
            let k = self.sensor.intrinsics;
            // Mirrored, pixel u shows what was at w - 1 - u: x' = (w - 1 - 2·cx)·z/fx - x.
            let flip = |p: &Vector3<f32>| {
                let x =
                    if self.mirror { (self.sensor.width as f64 - 1.0 - 2.0 * k.cx) * p.z as f64 / k.fx - p.x as f64 } else { p.x as f64 };
                Some([x, p.y as f64, p.z as f64])
            };
            hands.push(HandTruth {
                id: track.id,
                side: Some(track.side),
                joints: Some(g.joints.iter().map(flip).collect()),
                extended: Some(g.extended),
                visible_tips: Some(visible),
                letter: letter.map(|c| c.to_string()),
            });
        }
        FrameTruth { frame: i as u64, t_ms: t, hands }
    }

    /// A tip is visible when it projects inside the image, lies in the sensor's range, no
    /// other surface lies in front of it along its ray (1.5 mm tolerance), and its own
    /// fingertip cap hides it by at most 1.2·r (the pole at most ~37° past the silhouette,
    /// as perspective puts it for a finger pointing up or sideways).
    fn tip_visible(&self, hand: usize, finger: usize, tip: Vector3<f32>) -> bool {
        let (w, h) = (self.sensor.width as f32, self.sensor.height as f32);
        let Some([u, v]) = self.sensor.intrinsics.image_from_camera([tip.x, tip.y, tip.z]) else { return false };
        if !(u >= 1.0 && v >= 1.0 && u <= w - 2.0 && v <= h - 2.0) || tip.z < self.sensor.range_mm.0 || tip.z > self.sensor.range_mm.1 {
            return false;
        }
        self.tip_occlusion(hand, finger, tip).is_some_and(|(own, other)| other < 1.5 && own < 1.2 * self.tip_radius(hand, finger))
    }

    fn tip_radius(&self, hand: usize, finger: usize) -> f32 {
        self.script.script.hands.get(hand).map_or(7.0, |t| t.shape.segment_radius(finger, 2))
    }

    /// How far in front of `tip`, along its ray, the first surface of its own fingertip and
    /// of anything else lies (mm, 0 when nothing is in front).
    pub fn tip_occlusion(&self, hand: usize, finger: usize, tip: Vector3<f32>) -> Option<(f32, f32)> {
        let dist = tip.norm();
        if dist <= 0.0 {
            return None;
        }
        let dir = tip / dist;
        let own_part = crate::hand::part::digit(finger, 2);
        let (mut own, mut other) = (0.0f32, 0.0f32);
        for p in &self.scene.prims {
            if let Some(t) = ray_hit(p, dir) {
                let ahead = (dist - t).max(0.0);
                if p.hand == hand as u8 && p.part == own_part {
                    own = own.max(ahead);
                } else {
                    other = other.max(ahead);
                }
            }
        }
        Some((own, other))
    }

    /// The narrowest gap between two different hands' surfaces at frame `i` (mm, negative
    /// where they pass through each other; forearms count), with the two hands' script
    /// indices; `None` with fewer than two hands in the scene. A script whose hands
    /// interpenetrate renders a scene no user can make: a hand pushed through another.
    pub fn hand_gap_mm(&mut self, i: usize) -> Option<(f32, usize, usize)> {
        let mut present = Vec::new();
        self.build_scene(self.time_ms(i), &mut present);
        let mut best: Option<(f32, usize, usize)> = None;
        for (x, &(h1, _)) in present.iter().enumerate() {
            for &(h2, _) in &present[x + 1..] {
                for c1 in &self.geometry[h1].capsules {
                    for c2 in &self.geometry[h2].capsules {
                        let gap = segment_distance(c1.a, c1.b, c2.a, c2.b) - c1.radius - c2.radius;
                        if best.is_none_or(|(g, _, _)| gap < g) {
                            best = Some((gap, h1, h2));
                        }
                    }
                }
            }
        }
        best
    }

    /// The clean render of the last frame (exact depth, `INFINITY` where nothing was hit).
    pub fn clean_depth(&self) -> &[f32] {
        &self.renderer.depth
    }
}

/// The distance between segments `p0 p1` and `q0 q1` (Ericson, *Real-Time Collision
/// Detection*, 5.1.9: the closest points' parameters, each clamped to its segment).
fn segment_distance(p0: Vector3<f32>, p1: Vector3<f32>, q0: Vector3<f32>, q1: Vector3<f32>) -> f32 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const EPS: f32 = 1e-9;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// Render `n` frames spread evenly over the built-in script `name` (for tests and
/// benchmarks that need depth frames in memory). `None` for an unknown script.
pub fn sample_frames(
    name: &str,
    kind: sensor::SensorKind,
    seed: u64,
    n: usize,
) -> Option<(Vec<crate::depth::DepthFrame>, crate::depth::Intrinsics)> {
    let sensor = SensorModel::new(kind);
    let mut s = Synth::new(library::builtin(name, &sensor)?, sensor, seed).ok()?;
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let step = (s.frames() / n.max(1)).max(1);
    let frames = (0..n)
        .map(|i| {
            s.render_frame((i * step).min(s.frames() - 1), &mut d, &mut l, &mut p);
            crate::depth::DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 }
        })
        .collect();
    Some((frames, sensor.intrinsics))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::sensor::SensorKind;

    fn synth(name: &str, kind: SensorKind) -> Synth {
        let sensor = SensorModel::new(kind);
        let script = library::builtin(name, &sensor).expect("builtin");
        Synth::new(script, sensor, 7).expect("synth")
    }

    /// The exactness requirement: the truth tip of every extended, visible finger
    /// lies on the rendered (clean) surface. The tip is the pole of the fingertip's cap, so
    /// the nearest pixel sample can sit up to √(2·r·δ) from it by curvature alone, δ the
    /// lateral offset of the nearest sample (up to a pixel diagonal); at 4× the sensor's
    /// resolution (δ ≤ 0.6 mm, r ≈ 7 mm) that bound is ≈ 3 mm, and every sampled error must
    /// fall under it.
    #[test]
    fn segment_distance_is_exact_on_known_cases() {
        let v = |x: f32, y: f32, z: f32| Vector3::new(x, y, z);
        // Crossing at right angles, 5 apart in z.
        assert!((segment_distance(v(-1.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, -1.0, 5.0), v(0.0, 1.0, 5.0)) - 5.0).abs() < 1e-5);
        // Parallel, overlapping: the gap between the lines.
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(4.0, 0.0, 0.0), v(1.0, 3.0, 0.0), v(6.0, 3.0, 0.0)) - 3.0).abs() < 1e-5);
        // Collinear, apart: end to end.
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(3.0, 0.0, 0.0), v(5.0, 0.0, 0.0)) - 2.0).abs() < 1e-5);
        // A point against a segment, beyond its end.
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0), v(3.0, 4.0, 0.0), v(3.0, 9.0, 0.0)) - 5.0).abs() < 1e-5);
    }

    /// No built-in script pushes one hand through another (or through another user's
    /// forearm), on either sensor, as written or randomised with the largest hands the
    /// measurements use (scale 1.2, a random roll and offset): those scenes cannot be made
    /// in front of a real camera, and their tips are scored against depth no sensor sees.
    #[test]
    fn builtin_scripts_keep_hands_apart() {
        let mut worst = Vec::new();
        for kind in [SensorKind::Tof, SensorKind::Kinect] {
            for ((name, _), seed) in library::BUILTIN.iter().flat_map(|n| [(n, None), (n, Some(1)), (n, Some(2)), (n, Some(3))]) {
                let sensor = SensorModel::new(kind);
                let mut script = library::builtin(name, &sensor).expect("builtin");
                if let Some(seed) = seed {
                    script = script.randomised(seed, Some(1.2)).0;
                }
                let mut s = Synth::new(script, sensor, 7).expect("synth");
                let mut w: Option<(f32, usize, usize, usize)> = None;
                for i in (0..s.frames()).step_by(2) {
                    if let Some((g, a, b)) = s.hand_gap_mm(i) {
                        if w.is_none_or(|x| g < x.0) {
                            w = Some((g, i, a, b));
                        }
                    }
                }
                if let Some(w) = w {
                    eprintln!("{kind:?} {name} {seed:?}: narrowest gap {:.1} mm at frame {} (hands {} and {})", w.0, w.1, w.2, w.3);
                    worst.push((kind, name.to_string(), seed, w));
                }
            }
        }
        let bad: Vec<_> = worst.iter().filter(|(_, _, _, w)| w.0 < -2.0).collect();
        assert!(bad.is_empty(), "hands pass through each other: {bad:?}");
    }

    #[test]
    fn visible_extended_tips_lie_on_the_rendered_surface() {
        let mut fine = SensorModel::new(SensorKind::Clean);
        fine.width *= 4;
        fine.height *= 4;
        let k0 = fine.intrinsics;
        fine.intrinsics = crate::depth::Intrinsics { fx: k0.fx * 4.0, fy: k0.fy * 4.0, cx: k0.cx * 4.0 + 1.5, cy: k0.cy * 4.0 + 1.5 };
        for name in ["counting", "swipe", "letters"] {
            let script = library::builtin(name, &SensorModel::new(SensorKind::Clean)).expect("builtin");
            let mut s = Synth::new(script, fine, 7).expect("synth");
            let k = s.sensor.intrinsics;
            let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
            let mut checked = 0;
            let mut worst = 0.0f32;
            for i in (0..s.frames()).step_by(9) {
                let truth = s.render_frame(i, &mut d, &mut l, &mut p);
                for hand in &truth.hands {
                    for (f, tip) in hand.scored_tips() {
                        let [u, v] = k.image_from_camera([tip[0] as f32, tip[1] as f32, tip[2] as f32]).expect("in front");
                        let mut best = f32::INFINITY;
                        for dv in -2..=2 {
                            for du in -2..=2 {
                                let (pu, pv) = (u.round() as i32 + du, v.round() as i32 + dv);
                                let idx = pv as usize * s.sensor.width as usize + pu as usize;
                                let z = s.clean_depth()[idx];
                                if z.is_finite() {
                                    let q = k.camera_from_image(pu as f32, pv as f32, z);
                                    let e =
                                        ((q[0] as f64 - tip[0]).powi(2) + (q[1] as f64 - tip[1]).powi(2) + (q[2] as f64 - tip[2]).powi(2))
                                            .sqrt();
                                    best = best.min(e as f32);
                                }
                            }
                        }
                        // A pole just past the silhouette is hidden by its own cap by `own`.
                        let (own, _) =
                            s.tip_occlusion(0, f, nalgebra::Vector3::new(tip[0] as f32, tip[1] as f32, tip[2] as f32)).expect("ray");
                        let bound = 3.0 + own;
                        assert!(
                            best < bound,
                            "{name} frame {i} finger {f}: nearest surface sample {best} mm from the truth tip (bound {bound})"
                        );
                        worst = worst.max(best);
                        checked += 1;
                    }
                }
            }
            assert!(checked > 20, "{name}: only {checked} tips checked");
            eprintln!("{name}: {checked} tips, worst {worst:.2} mm");
        }
    }

    /// Mirrored output is the camera's image reversed left to right, and the truth's joints
    /// land on the mirrored pixels.
    #[test]
    fn mirrored_frames_reverse_the_image_and_move_the_truth_with_it() {
        let (mut a, mut b) = (synth("counting", SensorKind::Clean), synth("counting", SensorKind::Clean));
        b.mirror = true;
        let (mut d1, mut l1, mut p1, mut d2, mut l2, mut p2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let t1 = a.render_frame(20, &mut d1, &mut l1, &mut p1);
        let t2 = b.render_frame(20, &mut d2, &mut l2, &mut p2);
        let w = a.sensor.width as usize;
        for (r1, r2) in d1.chunks_exact(w).zip(d2.chunks_exact(w)) {
            assert!(r1.iter().rev().eq(r2.iter()));
        }
        let k = a.sensor.intrinsics;
        let j1 = t1.hands[0].joints.as_ref().expect("joints");
        let j2 = t2.hands[0].joints.as_ref().expect("joints");
        for (p, q) in j1.iter().flatten().zip(j2.iter().flatten()) {
            let u = k.image_from_camera([p[0] as f32, p[1] as f32, p[2] as f32]).expect("in front")[0];
            let um = k.image_from_camera([q[0] as f32, q[1] as f32, q[2] as f32]).expect("in front")[0];
            assert!((um - (w as f32 - 1.0 - u)).abs() < 1e-2, "{u} mirrored to {um}");
        }
    }

    #[test]
    fn labels_mark_hand_parts_and_depth_is_in_range() {
        let mut s = synth("swipe", SensorKind::Tof);
        let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let truth = s.render_frame(10, &mut d, &mut l, &mut p);
        assert_eq!(truth.hands.len(), 1);
        let palm = l.iter().filter(|&&x| x == 2).count();
        let fingers = l.iter().filter(|&&x| (3..=17).contains(&x)).count();
        assert!(palm > 500 && fingers > 200, "palm {palm} px, fingers {fingers} px");
        assert!(d.iter().all(|&z| z == 0 || (150..=1100).contains(&z)));
        // The sequence says so, for the tracker's minimum-range rule.
        assert_eq!(s.meta().range_mm, Some([150.0, 1100.0]));
        assert_eq!(s.meta().min_range_mm(), Some(150.0));
        for (i, &lab) in l.iter().enumerate() {
            if lab != 0 {
                assert!(d[i] != 0, "a labelled pixel has depth");
            }
        }
    }
}

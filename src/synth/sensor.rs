//! Sensor models: turn a clean render into what a real depth camera reports.
//!
//! - `tof`: a 320x240 time-of-flight camera (the Senz3D of ICVL, 0.2–1 m): Gaussian noise
//!   that grows with depth and at grazing angles, flying pixels that mix foreground and
//!   background depth at edges, random and grazing-angle dropouts.
//! - `kinect`: Kinect v1 structured light at 640x480 (0.5–3 m useful): noise ∝ z², depth
//!   quantised through the 11-bit disparity (z in cm = 100/(−0.0030711016·d + 3.3309495161),
//!   a step of ≈3.1 mm at 1 m), the shadow band where the projector (75 mm baseline) cannot
//!   see past a near edge, and holes where a finger points at the sensor or the surface is
//!   seen at a grazing angle.
//! - `clean`: exact depth rounded to the millimetre, same camera as `tof`.
//!
//! Figures from `hand-model-facts.md` §5. Cost: one pass over the image plus a row scan for
//! the Kinect shadow. Allocates nothing after the first frame.

use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

use super::render::{Prim, Renderer, HIT_TABLE, HIT_WALL, NO_HIT};
use crate::depth::Intrinsics;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    Tof,
    Kinect,
    Clean,
}

impl SensorKind {
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Tof => "tof",
            SensorKind::Kinect => "kinect",
            SensorKind::Clean => "clean",
        }
    }
}

/// A sensor: its camera and its error model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    pub kind: SensorKind,
    pub width: u32,
    pub height: u32,
    pub intrinsics: Intrinsics,
    /// Readings outside this range are 0.
    pub range_mm: (f32, f32),
    /// Multiplies every noise term (1.0 nominal); randomised variants vary it.
    pub noise_scale: f32,
    /// Depth of the user's body for scripts that do not say (mm).
    pub body_depth_mm: f32,
    /// Which error model the sensor follows.
    pub profile: Profile,
}

/// How faithfully the sensor model follows the real camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Independent per-pixel noise and dropouts, the shadow right of near edges: the model
    /// the fingertip figures of `docs/measurements.md` were measured on.
    #[default]
    Basic,
    /// The Kinect measured against real frames (`scripts/measure-realism.sh`): depth from
    /// a correlation window, so fingers held together merge and outlines fatten at depth
    /// edges; about 1 mm of residual noise; almost no holes inside the hand; the projector's
    /// shadow left of near edges in the camera's own (unmirrored) image. Other sensors are
    /// unchanged by it.
    Measured,
}

/// Scratch of the sensor models, kept between frames.
#[derive(Debug, Default)]
pub struct SensorScratch {
    z: Vec<f32>,
    labels: Vec<u8>,
}

const KINECT_A: f32 = -0.003_071_101_6;
const KINECT_B: f32 = 3.330_949_5;
const KINECT_BASELINE_MM: f32 = 75.0;

impl SensorModel {
    pub fn new(kind: SensorKind) -> Self {
        match kind {
            SensorKind::Tof | SensorKind::Clean => SensorModel {
                kind,
                width: 320,
                height: 240,
                intrinsics: Intrinsics::TOF_320X240,
                range_mm: (150.0, 1100.0),
                noise_scale: 1.0,
                body_depth_mm: 800.0,
                profile: Profile::Basic,
            },
            SensorKind::Kinect => SensorModel {
                kind,
                width: 640,
                height: 480,
                intrinsics: Intrinsics::KINECT_640X480,
                range_mm: (400.0, 4000.0),
                noise_scale: 1.0,
                body_depth_mm: 1450.0,
                profile: Profile::Basic,
            },
        }
    }

    /// The `sensor` string written into `sequence.json`.
    pub fn description(&self) -> String {
        match self.kind {
            SensorKind::Tof => "synthetic-tof (320x240 time-of-flight model)".into(),
            SensorKind::Kinect if self.profile == Profile::Measured => {
                "synthetic-kinect (Kinect v1 structured-light model, measured against real frames)".into()
            }
            SensorKind::Kinect => "synthetic-kinect (Kinect v1 structured-light model)".into(),
            SensorKind::Clean => "synthetic-clean (exact depth)".into(),
        }
    }

    /// Turn the clean render into sensor depth (mm, u16) and labels (0 where no reading).
    pub fn apply(
        &self,
        r: &Renderer,
        prims: &[Prim],
        rng: &mut impl RngCore,
        scratch: &mut SensorScratch,
        depth: &mut Vec<u16>,
        labels: &mut Vec<u8>,
    ) {
        if self.kind == SensorKind::Kinect && self.profile == Profile::Measured {
            self.kinect_measured(r, rng, scratch, depth, labels);
            return;
        }
        let n = r.depth.len();
        depth.clear();
        depth.resize(n, 0);
        labels.clear();
        labels.extend_from_slice(&r.labels);
        let w = r.width as usize;
        let h = r.height as usize;
        let (lo, hi) = self.range_mm;
        let ns = self.noise_scale;
        for i in 0..n {
            let z = r.depth[i];
            if !(z.is_finite() && z >= lo && z <= hi) {
                continue;
            }
            let mut zz = z;
            let cos = facing_cos(r, prims, i);
            match self.kind {
                SensorKind::Clean => {}
                SensorKind::Tof => {
                    if rng.random::<f32>() < 0.003 * ns || (cos < 0.12 && rng.random::<f32>() < 0.8) {
                        continue;
                    }
                    // Flying pixel: mixes with a neighbour across a depth edge.
                    let (x, y) = (i % w, i / w);
                    let mut far = z;
                    for (dx, dy) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)] {
                        let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                        if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                            let zn = r.depth[ny as usize * w + nx as usize];
                            if zn.is_finite() && (zn - z).abs() > (far - z).abs() {
                                far = zn;
                            }
                        }
                    }
                    if (far - z).abs() > 25.0 && rng.random::<f32>() < 0.5 {
                        let m: f32 = rng.random_range(0.15..0.85);
                        zz = z + (far - z) * m;
                        labels[i] = if m > 0.5 { 0 } else { labels[i] };
                    }
                    let zm = zz / 1000.0;
                    let sigma = ns * (0.7 + 1.8 * zm * zm) / cos.max(0.35);
                    zz += sigma * gauss(rng);
                }
                SensorKind::Kinect => {
                    if cos < 0.2 && rng.random::<f32>() < 0.7 {
                        continue;
                    }
                    if points_at_sensor(r, prims, i) && rng.random::<f32>() < 0.75 {
                        continue;
                    }
                    if rng.random::<f32>() < 0.002 * ns {
                        continue;
                    }
                    let zm = zz / 1000.0;
                    zz += ns * (0.5 + 2.4 * zm * zm) * gauss(rng);
                    // Quantise through the disparity.
                    let d = ((100.0 / (zz / 10.0) - KINECT_B) / KINECT_A).round();
                    zz = 1000.0 / (KINECT_A * d + KINECT_B);
                }
            }
            if zz.is_finite() && zz >= lo && zz <= hi {
                depth[i] = zz.round() as u16;
            }
        }
        if self.kind == SensorKind::Kinect {
            self.kinect_shadow(r, depth);
        }
        for i in 0..n {
            if depth[i] == 0 {
                labels[i] = 0;
            }
        }
    }

    /// The measured Kinect (see [`Profile::Measured`]).
    fn kinect_measured(&self, r: &Renderer, rng: &mut impl RngCore, sc: &mut SensorScratch, depth: &mut Vec<u16>, labels: &mut Vec<u8>) {
        let n = r.depth.len();
        let radius = ((3 * r.width + 320) / 640).max(1) as usize;
        correlation_window(r, radius, sc);
        depth.clear();
        depth.resize(n, 0);
        labels.clear();
        labels.extend_from_slice(&sc.labels);
        let (lo, hi) = self.range_mm;
        let ns = self.noise_scale;
        for i in 0..n {
            let z = sc.z[i];
            if !(z.is_finite() && z >= lo && z <= hi) || rng.random::<f32>() < 0.0005 * ns {
                continue;
            }
            let zm = z / 1000.0;
            let zz = z + ns * (0.2 + 0.5 * zm * zm) * gauss(rng);
            let d = ((100.0 / (zz / 10.0) - KINECT_B) / KINECT_A).round();
            let zz = 1000.0 / (KINECT_A * d + KINECT_B);
            if zz.is_finite() && zz >= lo && zz <= hi {
                depth[i] = zz.round() as u16;
            }
        }
        shadow_left_of_near_edges(r.width as usize, self.intrinsics.fx as f32 * KINECT_BASELINE_MM, radius + 1, &sc.z, depth);
        for i in 0..n {
            if depth[i] == 0 {
                labels[i] = 0;
            }
        }
    }

    /// Pixels the projector cannot light: scanning a row left to right, a surface whose
    /// projector column falls behind one already seen is in shadow (the band right of a
    /// near edge, f·b·(1/z_near − 1/z_far) pixels wide).
    fn kinect_shadow(&self, r: &Renderer, depth: &mut [u16]) {
        let w = r.width as usize;
        let fb = self.intrinsics.fx as f32 * KINECT_BASELINE_MM;
        for v in 0..r.height as usize {
            let mut max_up = f32::NEG_INFINITY;
            for u in 0..w {
                let i = v * w + u;
                let z = r.depth[i];
                if !z.is_finite() {
                    continue;
                }
                let up = u as f32 + fb / z;
                if up < max_up - 0.5 {
                    depth[i] = 0;
                } else {
                    max_up = max_up.max(up);
                }
            }
        }
    }
}

/// Depth as a structured-light camera measures it: by matching a window of the projected
/// pattern, so each reading is the depth of the surface that fills most of the window
/// round the pixel. Where a nearer surface fills at least a quarter of the window it wins
/// (outlines fatten, narrow gaps between fingers close); elsewhere the reading is the mean
/// of the window's readings within 25 mm of the pixel's own. Pixels whose window samples
/// all lie on one smooth surface keep their depth, so the full window is read only near
/// depth edges.
fn correlation_window(r: &Renderer, radius: usize, sc: &mut SensorScratch) {
    const NEAR_MM: f32 = 25.0;
    let (w, h) = (r.width as usize, r.height as usize);
    sc.z.clear();
    sc.z.extend_from_slice(&r.depth);
    sc.labels.clear();
    sc.labels.extend_from_slice(&r.labels);
    let rr = radius as i64;
    let at = |u: i64, v: i64| -> Option<usize> { (u >= 0 && v >= 0 && u < w as i64 && v < h as i64).then(|| v as usize * w + u as usize) };
    for v in 0..h as i64 {
        for u in 0..w as i64 {
            let i = v as usize * w + u as usize;
            let zc = r.depth[i];
            let smooth = zc.is_finite()
                && (-1..=1).all(|a| (-1..=1).all(|b| at(u + a * rr, v + b * rr).is_none_or(|j| (r.depth[j] - zc).abs() < NEAR_MM)));
            if smooth {
                continue;
            }
            let (mut zmin, mut jmin, mut count) = (f32::INFINITY, i, 0usize);
            for dv in -rr..=rr {
                for du in -rr..=rr {
                    if let Some(j) = at(u + du, v + dv) {
                        count += 1;
                        if r.depth[j] < zmin {
                            (zmin, jmin) = (r.depth[j], j);
                        }
                    }
                }
            }
            if !zmin.is_finite() {
                continue;
            }
            let (mut near, mut near_sum, mut own, mut own_sum) = (0usize, 0.0f32, 0usize, 0.0f32);
            for dv in -rr..=rr {
                for du in -rr..=rr {
                    let Some(j) = at(u + du, v + dv) else { continue };
                    let z = r.depth[j];
                    if z < zmin + NEAR_MM {
                        near += 1;
                        near_sum += z;
                    }
                    if zc.is_finite() && (z - zc).abs() < NEAR_MM {
                        own += 1;
                        own_sum += z;
                    }
                }
            }
            if zc > zmin + NEAR_MM && 4 * near >= count {
                sc.z[i] = near_sum / near as f32;
                sc.labels[i] = r.labels[jmin];
            } else if own > 0 {
                sc.z[i] = own_sum / own as f32;
            }
        }
    }
}

/// The projector (75 mm beside the camera) cannot light what a nearer surface hides from
/// it: scanning each row right to left, a surface whose projector column falls beyond one
/// already seen is in shadow, the band left of a near edge in the camera's own image. A
/// shadow narrower than `min_run` pixels (a finger's shadow on the palm just behind it)
/// leaves enough of the pattern in the correlation window to be read through.
fn shadow_left_of_near_edges(w: usize, fb: f32, min_run: usize, z: &[f32], depth: &mut [u16]) {
    for (row_z, row_d) in z.chunks_exact(w).zip(depth.chunks_exact_mut(w)) {
        let mut min_up = f32::INFINITY;
        let mut run = 0usize;
        for u in (0..w).rev() {
            let zz = row_z[u];
            let shadowed = zz.is_finite() && {
                let up = u as f32 - fb / zz;
                let s = up > min_up + 0.5;
                if !s {
                    min_up = min_up.min(up);
                }
                s
            };
            if shadowed {
                run += 1;
            } else {
                if run >= min_run {
                    row_d[u + 1..u + 1 + run].fill(0);
                }
                run = 0;
            }
        }
        if run >= min_run {
            row_d[..run].fill(0);
        }
    }
}

/// Cosine between the surface normal and the direction back to the camera.
fn facing_cos(r: &Renderer, prims: &[Prim], i: usize) -> f32 {
    match r.hit[i] {
        NO_HIT => 0.0,
        HIT_WALL => r.ray(i).z,
        HIT_TABLE => r.ray(i).y,
        k => prims.get(k as usize).map_or(1.0, |p| (-r.normal_at(i, p).dot(&r.ray(i))).max(0.0)),
    }
}

/// A fingertip segment whose axis points within 35° of the camera ray.
fn points_at_sensor(r: &Renderer, prims: &[Prim], i: usize) -> bool {
    let Some(p) = prims.get(r.hit[i] as usize) else { return false };
    let distal = p.part >= 5 && p.part <= 17 && (p.part - 2) % 3 == 0;
    if !distal {
        return false;
    }
    let axis = p.b - p.a;
    let len = axis.norm();
    len > 1e-3 && (-axis.dot(&r.ray(i)) / len) > 0.82
}

/// An approximately standard normal sample from one 64-bit draw (Irwin–Hall of four
/// 16-bit uniforms, rescaled to unit variance): cheap enough for every pixel.
#[inline]
pub fn gauss(rng: &mut impl RngCore) -> f32 {
    let x = rng.next_u64();
    let s = (x & 0xffff) + ((x >> 16) & 0xffff) + ((x >> 32) & 0xffff) + (x >> 48);
    (s as f32 / 65535.0 - 2.0) * 1.732_050_8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::render::Scene;
    use nalgebra::Vector3;
    use rand::SeedableRng;

    #[test]
    fn gauss_has_unit_variance() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let xs: Vec<f32> = (0..200_000).map(|_| gauss(&mut rng)).collect();
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / xs.len() as f32;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.02, "{mean} {var}");
    }

    /// Two 18 mm fingers with a 3 mm gap, 800 mm away, before a wall at 1500 mm.
    fn two_fingers(profile: Profile) -> (Vec<u16>, usize) {
        let s = SensorModel { profile, ..SensorModel::new(SensorKind::Kinect) };
        let mut r = Renderer::new(s.width, s.height, s.intrinsics);
        let mut scene = Scene { wall_z_mm: Some(1500.0), ..Default::default() };
        for x in [-10.5, 10.5] {
            scene.prims.push(Prim { a: Vector3::new(x, -150.0, 800.0), b: Vector3::new(x, 150.0, 800.0), radius: 9.0, part: 8, hand: 0 });
        }
        r.render(&scene);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let (mut d, mut l) = (Vec::new(), Vec::new());
        s.apply(&r, &scene.prims, &mut rng, &mut SensorScratch::default(), &mut d, &mut l);
        (d, 240 * 640)
    }

    #[test]
    fn measured_kinect_closes_narrow_gaps_and_shadows_left_of_near_edges() {
        let (basic, row) = two_fingers(Profile::Basic);
        let (measured, _) = two_fingers(Profile::Measured);
        // The gap (about 2 px) shows the wall to the basic model and the fingers to the
        // measured one, whose correlation window the fingers fill.
        let gap = row + 320;
        assert!(basic[gap] == 0 || basic[gap] > 1400, "basic gap {}", basic[gap]);
        assert!((780..820).contains(&measured[gap]), "measured gap {}", measured[gap]);
        // The shadow falls left of the fingers, none right of them.
        // The outer edges lie 14 px either side of the centre; the band is
        // f·b·(1/800 − 1/1500) ≈ 26 px wide.
        let zeros = |a: usize, b: usize| (a..b).filter(|&u| measured[row + u] == 0).count();
        assert!(zeros(320 - 36, 320 - 18) >= 16, "left band {}", zeros(320 - 36, 320 - 18));
        assert_eq!(zeros(320 + 18, 320 + 42), 0);
        // Smooth: the fingers' fronts read within a disparity step or two of each other.
        let front: Vec<u16> = (row..row + 640 * 40).step_by(640).map(|i| measured[i + 320 - 14]).collect();
        let (lo, hi) = (front.iter().min().copied().unwrap_or(0), front.iter().max().copied().unwrap_or(0));
        assert!(lo > 0 && hi - lo <= 5, "finger front reads {lo}..{hi}");
    }

    #[test]
    fn kinect_quantises_and_shadows_right_of_near_edges() {
        let s = SensorModel::new(SensorKind::Kinect);
        let mut r = Renderer::new(s.width, s.height, s.intrinsics);
        let mut scene = Scene { wall_z_mm: Some(1500.0), ..Default::default() };
        // A vertical bar at 800 mm in front of the wall, centred on the image.
        scene.prims.push(Prim { a: Vector3::new(0.0, -300.0, 800.0), b: Vector3::new(0.0, 300.0, 800.0), radius: 30.0, part: 2, hand: 0 });
        r.render(&scene);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let (mut d, mut l) = (Vec::new(), Vec::new());
        s.apply(&r, &scene.prims, &mut rng, &mut SensorScratch::default(), &mut d, &mut l);
        let row = 240 * 640;
        // Shadow band ≈ f·b·(1/800 − 1/1500) ≈ 25.7 px right of the bar's right edge (≈ 22 px).
        let right_edge = 320 + (30.0 * 588.03 / 800.0) as usize;
        let zeros = (right_edge + 2..right_edge + 40).filter(|&u| d[row + u] == 0).count();
        assert!((20..=30).contains(&zeros), "shadow band of {zeros} px");
        assert!(d[row + 100] != 0 && d[row + 319] != 0, "wall left of the bar and the bar itself are seen");
        // Quantised wall: values lie on the disparity grid (1500 mm → step ≈ 7 mm).
        let mut seen: Vec<u16> = (0..200).map(|u| d[row + u]).filter(|&z| z != 0).collect();
        seen.sort();
        seen.dedup();
        assert!(seen.windows(2).all(|w| w[1] - w[0] >= 5), "{seen:?}");
    }
}

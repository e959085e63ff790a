//! How close renders come to real depth: `cargo run --release --example realism -- REAL_SEQ
//! [--variants N] [--seed S] [--montage OUT.png]`, where REAL_SEQ holds real hand crops with a
//! letter per frame (the Surrey ASL crops). `scripts/measure-realism.sh` runs it.
//!
//! It renders the 24 letters with the Kinect model (signers' variation drawn from `--seed`),
//! crops each render as the real crops are cut (a box round the hand, nothing outside it),
//! and compares the two sets:
//! - letters: a nearest-neighbour matcher over 32x32 features (the hand's mask and its depth
//!   relative to the hand's median, centred on the hand), trained on the renders only and
//!   tested on the real crops; a check of the renderer, not the product's classifier;
//! - the sensor's statistics, each over both sets: the residual of a plane fitted to 5x5
//!   windows inside the hand (median, and the fraction over 3 mm), the fraction of the
//!   hand's filled outline with no reading, the shadow band (zero readings beside the hand
//!   in its rows, as a fraction of the crop, and the side it falls on), and the outline's
//!   complexity (boundary length squared over area).

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use touchless::depth::{self, DepthFrame, Side};
use touchless::hand::{Joint, LETTERS};
use touchless::synth::script::{HandTrack, Key, SceneOptions, Script};
use touchless::synth::sensor::{Profile, SensorKind, SensorModel};
use touchless::synth::Synth;

const FEAT: usize = 32;
/// A reading belongs to the hand when it lies within this of the hand's nearest readings.
const HAND_DEPTH_MM: f32 = 150.0;

/// A depth window (mm, 0 = no reading).
struct Crop {
    w: usize,
    h: usize,
    z: Vec<f32>,
}

impl Crop {
    fn at(&self, u: i64, v: i64) -> f32 {
        if u < 0 || v < 0 || u >= self.w as i64 || v >= self.h as i64 {
            0.0
        } else {
            self.z[v as usize * self.w + u as usize]
        }
    }

    /// The hand: readings within `HAND_DEPTH_MM` of the 2nd percentile of the crop's depth.
    fn mask(&self) -> Vec<bool> {
        let mut zs: Vec<f32> = self.z.iter().copied().filter(|&z| z > 0.0).collect();
        if zs.is_empty() {
            return vec![false; self.z.len()];
        }
        zs.sort_by(f32::total_cmp);
        let near = zs[zs.len() / 50];
        self.z.iter().map(|&z| z > 0.0 && z <= near + HAND_DEPTH_MM).collect()
    }
}

/// The smallest box holding every reading of a frame, as a crop.
fn crop_readings(f: &DepthFrame) -> Option<Crop> {
    let (w, h) = (f.width as usize, f.height as usize);
    let (mut u0, mut u1, mut v0, mut v1) = (w, 0, h, 0);
    for v in 0..h {
        for u in 0..w {
            if f.raw[v * w + u] > 0 {
                (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
            }
        }
    }
    if u0 > u1 {
        return None;
    }
    let (cw, ch) = (u1 - u0 + 1, v1 - v0 + 1);
    let mut z = Vec::with_capacity(cw * ch);
    for v in v0..=v1 {
        for u in u0..=u1 {
            z.push(f.raw[v * w + u] as f32 * f.scale_mm);
        }
    }
    Some(Crop { w: cw, h: ch, z })
}

/// The matcher's features: mask and relative depth, resampled into a square round the
/// mask's bounding box.
fn features(c: &Crop) -> Vec<f32> {
    let m = c.mask();
    let (mut u0, mut u1, mut v0, mut v1) = (c.w, 0, c.h, 0);
    let mut zs = Vec::new();
    for v in 0..c.h {
        for u in 0..c.w {
            if m[v * c.w + u] {
                (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
                zs.push(c.z[v * c.w + u]);
            }
        }
    }
    let mut out = vec![0.0; 2 * FEAT * FEAT];
    if zs.is_empty() {
        return out;
    }
    zs.sort_by(f32::total_cmp);
    let med = zs[zs.len() / 2];
    let side = (u1 - u0).max(v1 - v0) as f32 + 1.0;
    let (cu, cv) = ((u0 + u1) as f32 / 2.0, (v0 + v1) as f32 / 2.0);
    for y in 0..FEAT {
        for x in 0..FEAT {
            let u = (cu + (x as f32 + 0.5 - FEAT as f32 / 2.0) * side / FEAT as f32).floor() as i64;
            let v = (cv + (y as f32 + 0.5 - FEAT as f32 / 2.0) * side / FEAT as f32).floor() as i64;
            let inside = u >= 0 && v >= 0 && (u as usize) < c.w && (v as usize) < c.h && m[v as usize * c.w + u as usize];
            let k = y * FEAT + x;
            if inside {
                out[k] = 1.0;
                out[FEAT * FEAT + k] = ((c.at(u, v) - med) / 40.0).clamp(-1.5, 1.5);
            }
        }
    }
    out
}

#[derive(Default, Clone, Copy)]
struct Stats {
    residual_mm: f64,
    over_3mm: f64,
    holes: f64,
    shadow: f64,
    /// Shadow pixels left of the hand minus those right of it, over their sum.
    shadow_side: f64,
    complexity: f64,
}

fn stats(c: &Crop) -> Stats {
    let m = c.mask();
    let idx = |u: usize, v: usize| v * c.w + u;
    // Plane residuals in 5x5 windows lying wholly on the hand with < 20 mm of relief.
    let (mut res, mut over, mut n) = (Vec::new(), 0usize, 0usize);
    for v in 2..c.h.saturating_sub(2) {
        for u in 2..c.w.saturating_sub(2) {
            let mut pts = [(0.0f64, 0.0f64, 0.0f64); 25];
            let mut ok = true;
            let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
            for (k, (dv, du)) in (-2i64..=2).flat_map(|a| (-2i64..=2).map(move |b| (a, b))).enumerate() {
                let (uu, vv) = ((u as i64 + du) as usize, (v as i64 + dv) as usize);
                if !m[idx(uu, vv)] {
                    ok = false;
                    break;
                }
                let z = c.z[idx(uu, vv)];
                (lo, hi) = (lo.min(z), hi.max(z));
                pts[k] = (du as f64, dv as f64, z as f64);
            }
            if !ok || hi - lo > 20.0 {
                continue;
            }
            let r = plane_residual(&pts);
            res.push(r.abs());
            n += 1;
            if r.abs() > 3.0 {
                over += 1;
            }
        }
    }
    res.sort_by(f64::total_cmp);
    let residual_mm = res.get(res.len() / 2).copied().unwrap_or(f64::NAN);
    // Holes: readings missing inside the filled outline (not reachable from the crop's
    // border through non-hand pixels).
    let outside = flood_outside(c.w, c.h, &m);
    let filled = (0..m.len()).filter(|&i| !outside[i]).count();
    let holes = (0..m.len()).filter(|&i| !outside[i] && !m[i] && c.z[i] == 0.0).count();
    // Shadow: runs of zero readings that touch the hand in its row.
    let (mut left, mut right) = (0usize, 0usize);
    for v in 0..c.h {
        for u in 0..c.w {
            if !m[idx(u, v)] || u == 0 {
                continue;
            }
            if !m[idx(u - 1, v)] && c.z[idx(u - 1, v)] == 0.0 {
                let mut k = u - 1;
                loop {
                    left += 1;
                    if k == 0 || m[idx(k - 1, v)] || c.z[idx(k - 1, v)] != 0.0 {
                        break;
                    }
                    k -= 1;
                }
            }
        }
        for u in 0..c.w.saturating_sub(1) {
            if m[idx(u, v)] && !m[idx(u + 1, v)] && c.z[idx(u + 1, v)] == 0.0 {
                let mut k = u + 1;
                while k < c.w && !m[idx(k, v)] && c.z[idx(k, v)] == 0.0 {
                    right += 1;
                    k += 1;
                }
            }
        }
    }
    let area = m.iter().filter(|&&x| x).count();
    let mut edges = 0usize;
    for v in 0..c.h as i64 {
        for u in 0..c.w as i64 {
            if !m[idx(u as usize, v as usize)] {
                continue;
            }
            for (du, dv) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (x, y) = (u + du, v + dv);
                if x < 0 || y < 0 || x >= c.w as i64 || y >= c.h as i64 || !m[idx(x as usize, y as usize)] {
                    edges += 1;
                }
            }
        }
    }
    Stats {
        residual_mm,
        over_3mm: over as f64 / n.max(1) as f64,
        holes: holes as f64 / filled.max(1) as f64,
        shadow: (left + right) as f64 / (c.w * c.h) as f64,
        shadow_side: (left as f64 - right as f64) / (left + right).max(1) as f64,
        complexity: (edges * edges) as f64 / area.max(1) as f64,
    }
}

/// Residual at the centre of a least-squares plane through 25 points on a symmetric 5x5
/// grid: the plane's value at the centre is the points' mean, whatever its slope.
fn plane_residual(p: &[(f64, f64, f64); 25]) -> f64 {
    let mean = p.iter().map(|q| q.2).sum::<f64>() / p.len() as f64;
    p[12].2 - mean
}

fn flood_outside(w: usize, h: usize, m: &[bool]) -> Vec<bool> {
    let mut out = vec![false; w * h];
    let mut stack = Vec::new();
    for u in 0..w {
        stack.push((u, 0));
        stack.push((u, h - 1));
    }
    for v in 0..h {
        stack.push((0, v));
        stack.push((w - 1, v));
    }
    while let Some((u, v)) = stack.pop() {
        let i = v * w + u;
        if out[i] || m[i] {
            continue;
        }
        out[i] = true;
        if u > 0 {
            stack.push((u - 1, v));
        }
        if u + 1 < w {
            stack.push((u + 1, v));
        }
        if v > 0 {
            stack.push((u, v - 1));
        }
        if v + 1 < h {
            stack.push((u, v + 1));
        }
    }
    out
}

/// Render letter `c` as one variant signer would make it, Kinect model, mirrored as OpenNI
/// delivers it, and crop it as the real crops are cut.
fn render_letter(c: char, seed: u64, look: &Look) -> Option<Crop> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let sensor = SensorModel { profile: look.profile, ..SensorModel::new(SensorKind::Kinect) };
    let pos = [rng.random_range(-30.0..30.0), rng.random_range(-30.0..30.0), rng.random_range(-320.0..-180.0)];
    let extra = look.posture.get(&c).copied().unwrap_or([0.0; 3]);
    let rot = [
        look.roll + extra[0] + rng.random_range(-12.0..12.0),
        look.pitch + extra[1] + rng.random_range(-12.0..12.0),
        look.yaw + extra[2] + rng.random_range(-12.0..12.0),
    ];
    let mut shape = touchless::hand::HandShape { scale: look.scale * rng.random_range(0.94..1.06), ..Default::default() };
    shape.hand_breadth_mm *= look.breadth;
    for f in 0..5 {
        shape.finger_length[f] = rng.random_range(0.95..1.05);
    }
    let forearm = look.forearm + rng.random_range(-10.0..10.0);
    let key = |t| Key { forearm_pitch: forearm, ..Key::new(t, pos, rot, &c.to_string()) };
    let script = Script {
        name: format!("letter-{c}"),
        description: String::new(),
        duration_ms: 100.0,
        fps: 30.0,
        users: Vec::new(),
        hands: vec![HandTrack {
            id: 0,
            side: Side::Right,
            user: 0,
            shape,
            jitter_mm: 0.0,
            style_deg: std::array::from_fn(|_| {
                std::array::from_fn(|_| if look.style > 0.0 { rng.random_range(-look.style..look.style) } else { 0.0 })
            }),
            keys: vec![key(0.0), key(100.0)],
        }],
        gestures: None,
        // The real crops' room: a wall about 3.3 m away and no body behind the hand.
        scene: SceneOptions { blend_mm: look.blend_mm, body: false, wall_behind_mm: 1850.0, ..Default::default() },
        props: Vec::new(),
    };
    let mut s = Synth::new(script, sensor, seed).ok()?;
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let truth = s.render_frame(1, &mut d, &mut l, &mut p);
    // The crop: every hand or forearm reading within `look.radius_mm` of the palm's middle
    // (halfway from the wrist to the middle finger's knuckle), as the real crops keep the
    // hand and as much wrist as the hand leaves room for.
    let joints = truth.hands.first()?.joints.clone()?;
    let (wrist, knuckle) = (joints[Joint::Wrist.index()]?, joints[Joint::MiddleMcp.index()]?);
    let centre: [f64; 3] = std::array::from_fn(|a| 0.5 * (wrist[a] + knuckle[a]));
    let reach = look.radius_mm * shape.scale as f64;
    let (w, h) = (sensor.width as usize, sensor.height as usize);
    let (mut u0, mut u1, mut v0, mut v1) = (w, 0, h, 0);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if !(1..=17).contains(&s.renderer.labels[i]) {
                continue;
            }
            let q = sensor.intrinsics.camera_from_image(u as f32, v as f32, s.renderer.depth[i]);
            let d2: f64 = (0..3).map(|a| (q[a] as f64 - centre[a]).powi(2)).sum();
            if d2 < reach * reach {
                (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
            }
        }
    }
    if u0 > u1 {
        return None;
    }
    let m = 2;
    let (u0, u1, v0, v1) = (u0.saturating_sub(m), (u1 + m).min(w - 1), v0.saturating_sub(m), (v1 + m).min(h - 1));
    let mut f = DepthFrame::new(sensor.width, sensor.height, 1.0);
    for v in v0..=v1 {
        for u in u0..=u1 {
            // Mirrored: column u of the output is column w-1-u of the camera's image.
            let out = if look.mirror { w - 1 - u } else { u };
            f.raw[v * w + out] = d[v * w + u];
        }
    }
    crop_readings(&f)
}

/// What the renders are drawn with.
struct Look {
    blend_mm: f32,
    breadth: f32,
    /// The signer's mean hand orientation (degrees, camera frame, before mirroring).
    roll: f32,
    pitch: f32,
    yaw: f32,
    /// Each variant's joints turned up to this many degrees (a signer's own way).
    style: f32,
    /// Mirror the renders, as OpenNI delivers depth and the real crops are.
    mirror: bool,
    /// Per letter, a turn (roll, pitch, yaw, degrees) added to the signer's mean.
    posture: BTreeMap<char, [f32; 3]>,
    /// The forearm's pitch from the hand (degrees, + towards the back of the hand).
    forearm: f32,
    /// The signer's hand length against the default.
    scale: f32,
    /// The crop keeps what lies this near the palm's middle (mm, for a default hand).
    radius_mm: f64,
    profile: Profile,
}

/// The hand's shape in the crop: area (px), bounding box width and height, the angle of its
/// long axis from the image's vertical (degrees, + leaning right), and the depth's slope
/// across and down the image (mm per px).
fn geometry(c: &Crop) -> [f64; 6] {
    let m = c.mask();
    let pts: Vec<(f64, f64, f64)> = (0..m.len()).filter(|&i| m[i]).map(|i| ((i % c.w) as f64, (i / c.w) as f64, c.z[i] as f64)).collect();
    let n = pts.len().max(1) as f64;
    let (mu, mv, mz) = pts.iter().fold((0.0, 0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n, a.2 + p.2 / n));
    let (mut suu, mut svv, mut suv, mut suz, mut svz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
    for &(u, v, z) in &pts {
        let (du, dv, dz) = (u - mu, v - mv, z - mz);
        suu += du * du;
        svv += dv * dv;
        suv += du * dv;
        suz += du * dz;
        svz += dv * dz;
        (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
    }
    let angle = 0.5 * (2.0 * suv).atan2(svv - suu);
    let det = suu * svv - suv * suv;
    let (gu, gv) = if det.abs() > 1e-9 { ((suz * svv - svz * suv) / det, (svz * suu - suz * suv) / det) } else { (0.0, 0.0) };
    [n, u1 - u0 + 1.0, v1 - v0 + 1.0, -angle.to_degrees(), gu, gv]
}

/// Per letter, the turn of the hand (from a grid about the signer's mean) whose renders lie
/// nearest, in the matcher's features, to the calibrating real crops of that letter.
fn calibrate(real: &[(char, Crop)], calibrating: &[bool], look: &mut Look, seed: u64) {
    for &c in LETTERS.iter() {
        let target: Vec<Vec<f32>> =
            real.iter().zip(calibrating).filter(|((l, _), &k)| *l == c && k).map(|((_, k), _)| features(k)).collect();
        if target.is_empty() {
            continue;
        }
        let mut best = ([0.0f32; 3], f32::INFINITY);
        for roll in [-30.0, -15.0, 0.0, 15.0, 30.0] {
            for pitch in [-45.0, -30.0, -15.0, 0.0, 15.0] {
                for yaw in [-40.0, -20.0, 0.0, 20.0, 40.0] {
                    look.posture.insert(c, [roll, pitch, yaw]);
                    let feats: Vec<Vec<f32>> =
                        (0..3).filter_map(|k| render_letter(c, seed ^ 0xca1 ^ (k * 7919), look)).map(|k| features(&k)).collect();
                    let d: f32 = target.iter().map(|t| feats.iter().map(|f| distance(f, t)).fold(f32::INFINITY, f32::min)).sum::<f32>()
                        / target.len() as f32;
                    if d < best.1 {
                        best = ([roll, pitch, yaw], d);
                    }
                }
            }
        }
        look.posture.insert(c, best.0);
        println!("posture {c}: roll {:+.0} pitch {:+.0} yaw {:+.0} (distance {:.0})", best.0[0], best.0[1], best.0[2], best.1);
    }
}

fn distance(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn mean_stats(all: &[Stats]) -> Stats {
    let n = all.len().max(1) as f64;
    let mut m = Stats::default();
    for s in all {
        m.residual_mm += s.residual_mm / n;
        m.over_3mm += s.over_3mm / n;
        m.holes += s.holes / n;
        m.shadow += s.shadow / n;
        m.shadow_side += s.shadow_side / n;
        m.complexity += s.complexity / n;
    }
    m
}

fn gray(c: &Crop, tile: usize, out: &mut [u8], stride: usize, x0: usize, y0: usize) {
    let m = c.mask();
    let mut zs: Vec<f32> = (0..m.len()).filter(|&i| m[i]).map(|i| c.z[i]).collect();
    zs.sort_by(f32::total_cmp);
    let med = zs.get(zs.len() / 2).copied().unwrap_or(0.0);
    let side = c.w.max(c.h) as f32;
    for y in 0..tile {
        for x in 0..tile {
            let u = ((x as f32 + 0.5) * side / tile as f32 - (side - c.w as f32) / 2.0).floor() as i64;
            let v = ((y as f32 + 0.5) * side / tile as f32 - (side - c.h as f32) / 2.0).floor() as i64;
            let z = c.at(u, v);
            let g = if z == 0.0 {
                if u >= 0 && v >= 0 && (u as usize) < c.w && (v as usize) < c.h {
                    40 // no reading
                } else {
                    0
                }
            } else if m[v as usize * c.w + u as usize] {
                (200.0 - (z - med) * 2.5).clamp(90.0, 255.0) as u8
            } else {
                70
            };
            out[(y0 + y) * stride + x0 + x] = g;
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 2, "usage: realism REAL_SEQ [--variants N] [--seed S] [--montage OUT.png]");
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let variants: usize = opt("--variants").map_or(Ok(20), |s| s.parse())?;
    let seed: u64 = opt("--seed").map_or(Ok(1), |s| s.parse())?;
    let num = |name: &str, default: f32| opt(name).map_or(Ok(default), |s| s.parse::<f32>());
    let mut look = Look {
        blend_mm: num("--blend", 0.0)?,
        breadth: num("--breadth", 1.0)?,
        roll: num("--roll", 0.0)?,
        scale: num("--scale", 1.07)?,
        forearm: num("--forearm", 40.0)?,
        pitch: num("--pitch", 0.0)?,
        yaw: num("--yaw", 0.0)?,
        radius_mm: num("--radius", 95.0)? as f64,
        posture: BTreeMap::new(),
        mirror: !args.iter().any(|a| a == "--unmirrored"),
        style: num("--style", 0.0)?,
        profile: if args.iter().any(|a| a == "--measured") { Profile::Measured } else { Profile::Basic },
    };
    let mut r = depth::open(&args[1])?;
    let meta = r.meta().clone();
    let mut f = DepthFrame::new(meta.width, meta.height, meta.depth_scale_mm as f32);
    let mut real: Vec<(char, Crop)> = Vec::new();
    for i in 0..r.len() {
        r.read_frame(i, &mut f)?;
        let letter = r.truth(i).and_then(|t| t.hands.first()).and_then(|h| h.letter.clone()).and_then(|s| s.chars().next());
        if let (Some(c), Some(crop)) = (letter, crop_readings(&f)) {
            real.push((c, crop));
        }
    }
    anyhow::ensure!(!real.is_empty(), "{}: no frames with a letter", args[1]);
    // Which real crops calibrate the signer's posture (the first half of each letter's) and
    // which are held out from it.
    let mut seen: BTreeMap<char, usize> = BTreeMap::new();
    let calibrating: Vec<bool> = real
        .iter()
        .map(|(c, _)| {
            let k = seen.entry(*c).or_default();
            *k += 1;
            *k <= 3
        })
        .collect();
    if args.iter().any(|a| a == "--calibrate") {
        calibrate(&real, &calibrating, &mut look, seed);
    }
    let mut renders: Vec<(char, Crop)> = Vec::new();
    for (li, &c) in LETTERS.iter().enumerate() {
        for k in 0..variants {
            if let Some(crop) = render_letter(c, seed.wrapping_mul(1_000_003) + (li * 1000 + k) as u64, &look) {
                renders.push((c, crop));
            }
        }
    }
    let train: Vec<(char, Vec<f32>)> = renders.iter().map(|(c, k)| (*c, features(k))).collect();
    let mut per: BTreeMap<char, (usize, usize)> = BTreeMap::new();
    let mut confusion: Vec<(char, char)> = Vec::new();
    for (c, crop) in &real {
        let x = features(crop);
        let best = train.iter().min_by(|a, b| distance(&a.1, &x).total_cmp(&distance(&b.1, &x))).map(|t| t.0);
        let e = per.entry(*c).or_default();
        e.1 += 1;
        if best == Some(*c) {
            e.0 += 1;
        }
        confusion.push((*c, best.unwrap_or('?')));
    }
    let right: usize = per.values().map(|p| p.0).sum();
    let held: Vec<usize> = (0..real.len()).filter(|&i| !calibrating[i]).collect();
    let held_right = held.iter().filter(|&&i| confusion[i].0 == confusion[i].1).count();
    println!("letters: nearest neighbour over {} renders ({} per letter), real crops {}", train.len(), variants, real.len());
    println!("  accuracy {:.1}% ({right}/{})", 100.0 * right as f64 / real.len() as f64, real.len());
    println!(
        "  on the crops no posture was calibrated on (the last half of each letter's): {:.1}% ({held_right}/{})",
        100.0 * held_right as f64 / held.len().max(1) as f64,
        held.len()
    );
    let line: Vec<String> = per.iter().map(|(c, (k, n))| format!("{c} {k}/{n}")).collect();
    println!("  per letter: {}", line.join(", "));
    let wrong: Vec<String> = confusion.iter().filter(|(a, b)| a != b).map(|(a, b)| format!("{a}>{b}")).collect();
    println!("  real>matched: {}", wrong.join(" "));
    let rs = mean_stats(&real.iter().map(|(_, c)| stats(c)).collect::<Vec<_>>());
    let ss = mean_stats(&renders.iter().map(|(_, c)| stats(c)).collect::<Vec<_>>());
    println!("sensor statistics            real    render  render/real");
    let row = |name: &str, a: f64, b: f64| println!("  {name:<26} {a:>7.3} {b:>8.3} {:>8.2}", b / a);
    row("plane residual median (mm)", rs.residual_mm, ss.residual_mm);
    row("residual over 3 mm", rs.over_3mm, ss.over_3mm);
    row("holes in the outline", rs.holes, ss.holes);
    row("shadow band (of the crop)", rs.shadow, ss.shadow);
    row("shadow side (+1 left)", rs.shadow_side, ss.shadow_side);
    row("outline P^2/A", rs.complexity, ss.complexity);
    if args.iter().any(|a| a == "--geometry") {
        println!("geometry per letter, real | render: area px, box w x h, lean deg, dz/du dz/dv mm/px");
        for &c in LETTERS.iter() {
            let mean = |set: &[(char, Crop)]| {
                let g: Vec<[f64; 6]> = set.iter().filter(|(x, _)| *x == c).map(|(_, k)| geometry(k)).collect();
                let n = g.len().max(1) as f64;
                (0..6).map(|j| g.iter().map(|x| x[j]).sum::<f64>() / n).collect::<Vec<f64>>()
            };
            let (a, b) = (mean(&real), mean(&renders));
            let f = |g: &[f64]| format!("{:5.0} {:3.0}x{:3.0} {:+4.0} {:+5.2} {:+5.2}", g[0], g[1], g[2], g[3], g[4], g[5]);
            let st = |set: &[(char, Crop)]| {
                let m = mean_stats(&set.iter().filter(|(x, _)| *x == c).map(|(_, k)| stats(k)).collect::<Vec<_>>());
                let spread: Vec<f64> = set
                    .iter()
                    .filter(|(x, _)| *x == c)
                    .map(|(_, k)| {
                        let mk = k.mask();
                        let mut zs: Vec<f32> = (0..mk.len()).filter(|&i| mk[i]).map(|i| k.z[i]).collect();
                        zs.sort_by(f32::total_cmp);
                        if zs.is_empty() {
                            0.0
                        } else {
                            (zs[zs.len() * 9 / 10] - zs[zs.len() / 10]) as f64
                        }
                    })
                    .collect();
                let sp = spread.iter().sum::<f64>() / spread.len().max(1) as f64;
                format!("holes {:.3} P2/A {:3.0} relief {:3.0}", m.holes, m.complexity, sp)
            };
            println!("  {c}  {} {} | {} {}", f(&a), st(&real), f(&b), st(&renders));
        }
    }
    if let Some(path) = opt("--features") {
        // Per letter, the first real crop's features, its nearest render's and the nearest
        // render of its own letter: depth channel, grey 128 where the mask is empty.
        let (cell, cols) = (FEAT * 3, 3);
        let (w, h) = (cols * cell * 2 + 3 * cell, 12 * cell);
        let mut img = vec![0u8; w * h];
        let draw = |img: &mut Vec<u8>, f: &[f32], x0: usize, y0: usize| {
            for y in 0..FEAT * 3 {
                for x in 0..FEAT * 3 {
                    let k = (y / 3) * FEAT + x / 3;
                    img[(y0 + y) * w + x0 + x] = if f[k] > 0.0 { (170.0 - f[FEAT * FEAT + k] * 55.0).clamp(0.0, 255.0) as u8 } else { 20 };
                }
            }
        };
        for (li, &c) in LETTERS.iter().enumerate() {
            let Some((_, crop)) = real.iter().find(|(l, _)| *l == c) else { continue };
            let x = features(crop);
            let best = train.iter().min_by(|a, b| distance(&a.1, &x).total_cmp(&distance(&b.1, &x)));
            let own = train.iter().filter(|t| t.0 == c).min_by(|a, b| distance(&a.1, &x).total_cmp(&distance(&b.1, &x)));
            let (x0, y0) = ((li / 12) * (cols * cell + cell), (li % 12) * cell);
            draw(&mut img, &x, x0, y0);
            if let (Some(b), Some(o)) = (best, own) {
                draw(&mut img, &b.1, x0 + cell, y0);
                draw(&mut img, &o.1, x0 + 2 * cell, y0);
                println!("{c}: nearest {} at {:.0}, own at {:.0}", b.0, distance(&b.1, &x), distance(&o.1, &x));
            }
        }
        touchless::depth::png_io::write_gray8(std::path::Path::new(&path), w as u32, h as u32, &img)?;
    }
    if let Some(path) = opt("--sheet") {
        // One large tile per letter: the first real crop above the first render.
        let (tile, cols) = (128, 6);
        let (w, h) = (cols * tile, 8 * tile);
        let mut img = vec![0u8; w * h];
        for (li, &c) in LETTERS.iter().enumerate() {
            let (x, y) = ((li % cols) * tile, (li / cols) * 2 * tile);
            if let Some((_, k)) = real.iter().find(|(l, _)| *l == c) {
                gray(k, tile, &mut img, w, x, y);
            }
            if let Some((_, k)) = renders.iter().find(|(l, _)| *l == c) {
                gray(k, tile, &mut img, w, x, y + tile);
            }
        }
        touchless::depth::png_io::write_gray8(std::path::Path::new(&path), w as u32, h as u32, &img)?;
    }
    if let Some(path) = opt("--montage") {
        let tile = 64;
        let cols = 12;
        let (w, h) = (cols * tile, LETTERS.len() * tile);
        let mut img = vec![0u8; w * h];
        for (li, &c) in LETTERS.iter().enumerate() {
            for (k, (_, crop)) in real.iter().filter(|(x, _)| *x == c).take(6).enumerate() {
                gray(crop, tile, &mut img, w, k * tile, li * tile);
            }
            for (k, (_, crop)) in renders.iter().filter(|(x, _)| *x == c).take(6).enumerate() {
                gray(crop, tile, &mut img, w, (6 + k) * tile, li * tile);
            }
        }
        touchless::depth::png_io::write_gray8(std::path::Path::new(&path), w as u32, h as u32, &img)?;
        println!("montage: {path} (rows A-Y; six real crops, then six renders)");
    }
    Ok(())
}

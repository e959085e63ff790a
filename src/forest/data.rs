//! Training and test frames rendered from the scene families, with their part labels.

use rand::{Rng, SeedableRng};

use super::train::TrainFrame;
use crate::hand::LETTERS;
use crate::synth::family::family;
use crate::synth::sensor::{Profile, SensorKind, SensorModel};
use crate::synth::Synth;

/// Families kept out of the default training set, for measuring on scenes the forest never
/// saw.
pub use crate::synth::family::MEASURE_ONLY as HELD_OUT;

/// `count` frames, one per rendered scene, cycling through `families` and the two sensor
/// models (time-of-flight, and the Kinect with its measured profile); each scene's seed and
/// frame come from `seed`. The depth is kept on the hand's pixels only (labels 1-17).
pub fn render(families: &[&str], count: usize, seed: u64) -> Result<Vec<TrainFrame>, String> {
    render_rolled(families, count, seed, 0.0)
}

/// [`render`], each frame that shows no letter turned about the optical axis by an angle
/// drawn uniformly within ±`roll_deg` (degrees): the camera rolled, so the forest sees
/// hands at every turn in the image, as arms that come from above or from a side show them.
/// A letter's frames stay as rendered: its turn is part of it (H is U turned a quarter).
pub fn render_rolled(families: &[&str], count: usize, seed: u64, roll_deg: f32) -> Result<Vec<TrainFrame>, String> {
    if families.is_empty() {
        return Err("no families to render".into());
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0xf0e5);
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut out = Vec::with_capacity(count);
    let mut attempts = 0;
    while out.len() < count && attempts < 4 * count + 16 {
        let k = attempts;
        attempts += 1;
        let name = families[k % families.len()];
        let kind = if (k / families.len()) % 2 == 0 { SensorKind::Tof } else { SensorKind::Kinect };
        let sensor = SensorModel { profile: Profile::Measured, ..SensorModel::new(kind) };
        let script = family(name, &sensor, rng.random()).ok_or_else(|| format!("{name}: not a scene family"))?;
        let mut s = Synth::new(script, sensor, rng.random())?;
        let i = rng.random_range(0..s.frames());
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        let letter = truth
            .hands
            .first()
            .and_then(|h| h.letter.as_deref())
            .and_then(|c| c.chars().next())
            .and_then(|c| LETTERS.iter().position(|&x| x == c))
            .map(|i| i as u8);
        if letter.is_none() && roll_deg > 0.0 {
            let angle = rng.random_range(-roll_deg..=roll_deg).to_radians();
            let k = &sensor.intrinsics;
            roll(&mut d, &mut l, sensor.width as usize, [k.cx as f32, k.cy as f32], angle);
        }
        let hand = l.iter().filter(|&&x| (1..=17).contains(&x)).count();
        if hand < 200 {
            continue;
        }
        let depth = d.iter().zip(&l).map(|(&z, &x)| if (1..=17).contains(&x) { z } else { 0 }).collect();
        let (fx, fy) = (sensor.intrinsics.fx as f32, sensor.intrinsics.fy as f32);
        out.push(TrainFrame { width: sensor.width as usize, height: sensor.height as usize, depth, labels: l.clone(), letter, fx, fy });
    }
    Ok(out)
}

/// Turn a depth image and its labels by `angle` (radians) about the principal point `c`,
/// nearest neighbour: the image a camera rolled by `angle` about its optical axis sees (the
/// depth of each point is unchanged). What turns in from outside the image is background.
fn roll(depth: &mut [u16], labels: &mut [u8], width: usize, c: [f32; 2], angle: f32) {
    let height = depth.len() / width.max(1);
    let (src_d, src_l) = (depth.to_vec(), labels.to_vec());
    let (sin, cos) = angle.sin_cos();
    for v in 0..height {
        for u in 0..width {
            let (x, y) = (u as f32 - c[0], v as f32 - c[1]);
            // The source of output pixel (u, v): turned back by `angle`.
            let (su, sv) = ((cos * x + sin * y + c[0]).round(), (-sin * x + cos * y + c[1]).round());
            let i = v * width + u;
            if su >= 0.0 && sv >= 0.0 && (su as usize) < width && (sv as usize) < height {
                let j = sv as usize * width + su as usize;
                (depth[i], labels[i]) = (src_d[j], src_l[j]);
            } else {
                (depth[i], labels[i]) = (0, 0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_turn_about_the_centre_maps_each_pixel_to_its_opposite() {
        let (w, h) = (5, 3);
        let depth: Vec<u16> = (0..(w * h) as u16).collect();
        let labels: Vec<u8> = (0..(w * h) as u8).collect();
        let (mut d, mut l) = (depth.clone(), labels.clone());
        roll(&mut d, &mut l, w, [2.0, 1.0], std::f32::consts::PI);
        for i in 0..w * h {
            assert_eq!((d[i], l[i]), (depth[w * h - 1 - i], labels[w * h - 1 - i]), "pixel {i}");
        }
        // A quarter turn about a corner sends most of the image out of it.
        let (mut d, mut l) = (depth.clone(), labels);
        roll(&mut d, &mut l, w, [0.0, 0.0], std::f32::consts::FRAC_PI_2);
        assert_eq!(d[0], depth[0]);
        assert!(d.iter().filter(|&&x| x == 0).count() > w * h / 2, "{d:?}");
    }
}

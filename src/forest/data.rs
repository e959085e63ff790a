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
        let hand = l.iter().filter(|&&x| (1..=17).contains(&x)).count();
        if hand < 200 {
            continue;
        }
        let depth = d.iter().zip(&l).map(|(&z, &x)| if (1..=17).contains(&x) { z } else { 0 }).collect();
        let letter = truth
            .hands
            .first()
            .and_then(|h| h.letter.as_deref())
            .and_then(|c| c.chars().next())
            .and_then(|c| LETTERS.iter().position(|&x| x == c))
            .map(|i| i as u8);
        let (fx, fy) = (sensor.intrinsics.fx as f32, sensor.intrinsics.fy as f32);
        out.push(TrainFrame { width: sensor.width as usize, height: sensor.height as usize, depth, labels: l.clone(), letter, fx, fy });
    }
    Ok(out)
}

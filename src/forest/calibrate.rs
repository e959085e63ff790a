//! A calibrated letter confidence. The letter vote's share (the winning letter's part of all
//! the hand's votes) is no probability: a forest's shares stay low, and a hand showing no
//! letter still has a winner. So each band of the share is mapped to how often a letter with
//! that share was right, measured through the whole engine on rendered scenes: the letters
//! family (hands showing letters) and the other families (hands showing none, where every
//! letter is wrong). The map is made monotone (pool-adjacent-violators), so a larger share
//! never means less confidence, and stored in the forest file.

use std::sync::Arc;

use super::Forest;
use crate::depth::{DepthFrame, FrameTruth};
use crate::engine::{Engine, EngineConfig};
use crate::synth::family::family;
use crate::synth::sensor::{Profile, SensorKind, SensorModel};
use crate::synth::Synth;
use crate::track::TrackedFrame;

/// Bands of the share, each `1 / BAND_SCALE` wide; shares past the last are in it.
pub const BANDS: usize = 32;
const BAND_SCALE: f32 = 64.0;

/// The band a share falls in.
pub fn band(share: f32) -> usize {
    if share.is_nan() || share <= 0.0 {
        return 0;
    }
    ((share * BAND_SCALE) as usize).min(BANDS - 1)
}

/// Letters seen and letters right, per band.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    pub seen: [u64; BANDS],
    pub right: [u64; BANDS],
}

impl Tally {
    pub fn add(&mut self, share: f32, right: bool) {
        let b = band(share);
        self.seen[b] += 1;
        self.right[b] += u64::from(right);
    }

    /// The monotone map, × 255: pool-adjacent-violators over the bands with letters, each
    /// weighted by its count; a band with none takes the value of the band below it (0 at
    /// the bottom).
    pub fn table(&self) -> [u8; BANDS] {
        // Blocks of pooled bands: (first band, seen, right).
        let mut blocks: Vec<(usize, u64, u64)> = Vec::new();
        for b in (0..BANDS).filter(|&b| self.seen[b] > 0) {
            blocks.push((b, self.seen[b], self.right[b]));
            while blocks.len() > 1 {
                let (_, n1, r1) = blocks[blocks.len() - 1];
                let (_, n0, r0) = blocks[blocks.len() - 2];
                // Merge while the lower block is right more often than the upper.
                if (r0 as f64) * (n1 as f64) <= (r1 as f64) * (n0 as f64) {
                    break;
                }
                let last = blocks.pop().expect("two blocks");
                let prev = blocks.last_mut().expect("one block");
                prev.1 += last.1;
                prev.2 += last.2;
            }
        }
        let mut out = [0u8; BANDS];
        for b in 0..BANDS {
            let v = blocks.iter().rev().find(|blk| blk.0 <= b).map_or(0.0, |&(_, n, r)| r as f64 / n as f64);
            out[b] = (v * 255.0).round() as u8;
        }
        out
    }
}

/// Whether tracked `letter` is what the true hand nearest to `palm` (within 80 mm) shows;
/// `None` when no true hand is that near.
fn judged(truth: &FrameTruth, palm: [f32; 3], letter: char) -> Option<bool> {
    let d = |t: [f64; 3]| (0..3).map(|k| (t[k] - f64::from(palm[k])).powi(2)).sum::<f64>().sqrt();
    let (th, dist) = truth.hands.iter().filter_map(|t| t.palm_estimate().map(|p| (t, d(p)))).min_by(|a, b| a.1.total_cmp(&b.1))?;
    (dist <= 80.0).then(|| th.letter.as_deref().is_some_and(|s| s.starts_with(letter)))
}

/// Track `frames` frames of each scene (family, sensor, seed) with `forest` and tally its
/// letters against the truth. The engine's letters carry their raw share here: `forest` is
/// used without its calibration.
pub fn measure(forest: &Forest, scenes: &[(&str, SensorKind, u64)], frames: usize) -> anyhow::Result<Tally> {
    let raw = Arc::new(Forest { calibration: None, ..forest.clone() });
    let mut tally = Tally::default();
    let (mut depth, mut labels, mut present) = (Vec::new(), Vec::new(), Vec::new());
    let mut out = TrackedFrame::default();
    for &(name, kind, seed) in scenes {
        let sensor = SensorModel { profile: Profile::Measured, ..SensorModel::new(kind) };
        let script = family(name, &sensor, seed).ok_or_else(|| anyhow::anyhow!("{name}: not a scene family"))?;
        let mut synth = Synth::new(script, sensor, seed).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let meta = synth.meta();
        let mut engine = Engine::new(EngineConfig::default().for_sensor(meta.min_range_mm()));
        engine.set_forest(raw.clone());
        let n = synth.frames().min(frames);
        for i in 0..n {
            let truth = synth.render_frame(i, &mut depth, &mut labels, &mut present);
            let frame = DepthFrame { width: sensor.width, height: sensor.height, raw: depth.clone(), scale_mm: meta.depth_scale_mm as f32 };
            engine.process(&frame, &meta.intrinsics, synth.time_ms(i), &mut out);
            for h in out.hands() {
                let Some(l) = h.letter else { continue };
                if let Some(right) = judged(&truth, h.palm_mm, l.letter) {
                    tally.add(l.confidence, right);
                }
            }
        }
    }
    Ok(tally)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_is_monotone_weighted_and_fills_empty_bands() {
        let mut t = Tally::default();
        // Band 3: 1 of 10 right; band 5: 0 of 2 (a violation, pooled with band 3); band 8:
        // 3 of 4.
        for i in 0..10 {
            t.add(3.5 / BAND_SCALE, i == 0);
        }
        t.add(5.5 / BAND_SCALE, false);
        t.add(5.5 / BAND_SCALE, false);
        for i in 0..4 {
            t.add(8.5 / BAND_SCALE, i < 3);
        }
        let m = t.table();
        assert_eq!(m[0], 0, "nothing below the first letters");
        let pooled = (255.0_f64 / 12.0).round() as u8;
        assert_eq!(&m[3..8], &[pooled; 5], "bands 3 and 5 pooled: 1 of 12; 6 and 7 take it");
        assert_eq!(m[8], (255.0_f64 * 0.75).round() as u8);
        assert_eq!(m[BANDS - 1], m[8]);
        assert!(m.windows(2).all(|w| w[0] <= w[1]), "{m:?}");
    }

    /// The shipped forest carries its calibration (`scripts/train-shipped-forest.sh` makes it):
    /// a confidence that never falls as the share grows, low for the commonest low shares.
    #[test]
    fn the_shipped_forest_is_calibrated() {
        let f = crate::forest::stage::shipped().expect("shipped");
        let c = f.calibration.expect("calibrated");
        assert!(c.windows(2).all(|w| w[0] <= w[1]), "{c:?}");
        assert!(f.letter_confidence(0.08) < 0.5 && f.letter_confidence(0.08) > 0.0, "{c:?}");
    }

    /// One tree of one leaf.
    fn tiny() -> Forest {
        let node = super::super::Node { offsets: [0; 4], threshold: 0.0, next: super::super::LEAF };
        Forest { roots: vec![0], nodes: vec![node], leaves: vec![0; super::super::LEAF_BYTES], calibration: None }
    }

    #[test]
    fn a_calibrated_forest_round_trips_and_version_2_still_loads() {
        let mut f = tiny();
        // Version 2: no calibration flag, version word 2, its own checksum.
        let b = f.to_bytes();
        let mut v2 = b[..b.len() - 9].to_vec();
        v2[8..12].copy_from_slice(&2u32.to_le_bytes());
        let sum = super::super::fnv1a(&v2);
        v2.extend_from_slice(&sum.to_le_bytes());
        assert_eq!(Forest::from_bytes("v2", &v2).expect("v2 loads").calibration, None);
        let mut c = [0u8; BANDS];
        c[10] = 200;
        f.calibration = Some(c);
        let g = Forest::from_bytes("v3", &f.to_bytes()).expect("v3 loads");
        assert_eq!(g.calibration, Some(c));
        assert_eq!(g.letter_confidence(10.5 / BAND_SCALE), 200.0 / 255.0);
        // Cut inside the calibration block: truncated, named.
        let b = f.to_bytes();
        let cut = [&b[..b.len() - 20], &b[b.len() - 8..]].concat();
        assert!(Forest::from_bytes("cut", &cut).is_err());
    }
}

//! Scoring tracker output against ground truth, exactly as `docs/sequence-format.md`
//! ("Scoring") says, plus stage timings and plots.
//!
//! Fingertips per frame: the truth tips are the tip joints with `extended && visible_tips`;
//! all output tips of the frame and all its truth tips are paired by the assignment of least
//! total 3D distance; a pair within 10 mm is a true positive; recall = TP / truth tips,
//! precision = TP / output tips; the error statistics use every pair within 50 mm.

pub mod gestures;
pub mod parts;
pub mod plot;

use serde::Serialize;

use crate::depth::FrameTruth;
use crate::track::assign::Assigner;

/// A true positive is a pair within this distance (mm).
pub const TP_MM: f64 = 10.0;
/// Pairs within this distance count towards the error statistics (mm).
pub const ERROR_MM: f64 = 50.0;

/// Accumulates fingertip scores over frames.
#[derive(Debug, Default, Clone)]
pub struct TipScorer {
    pub truth_tips: usize,
    pub output_tips: usize,
    pub true_positives: usize,
    /// Distance of every assigned pair (mm), for the threshold curve.
    pub pair_mm: Vec<f64>,
    assigner: Assigner,
    cost: Vec<f32>,
    pairs: Vec<Option<usize>>,
    truth: Vec<[f64; 3]>,
}

impl TipScorer {
    /// Score one frame: `output` are the reported tip positions (mm, camera frame).
    pub fn add(&mut self, truth: &FrameTruth, output: &[[f64; 3]]) {
        self.truth.clear();
        for h in &truth.hands {
            self.truth.extend(h.scored_tips().map(|(_, p)| p));
        }
        self.truth_tips += self.truth.len();
        self.output_tips += output.len();
        let (rows, cols) = (self.truth.len(), output.len());
        if rows == 0 || cols == 0 {
            return;
        }
        self.cost.clear();
        for t in &self.truth {
            for o in output {
                self.cost.push(dist(*t, *o) as f32);
            }
        }
        self.assigner.solve(&self.cost, rows, cols, &mut self.pairs);
        for (r, c) in self.pairs.iter().enumerate() {
            if let Some(c) = c {
                let d = dist(self.truth[r], output[*c]);
                self.pair_mm.push(d);
                if d <= TP_MM {
                    self.true_positives += 1;
                }
            }
        }
    }

    pub fn report(&self) -> TipReport {
        let mut errs: Vec<f64> = self.pair_mm.iter().copied().filter(|&d| d <= ERROR_MM).collect();
        errs.sort_by(f64::total_cmp);
        TipReport {
            truth_tips: self.truth_tips,
            output_tips: self.output_tips,
            true_positives: self.true_positives,
            recall: ratio(self.true_positives, self.truth_tips),
            precision: ratio(self.true_positives, self.output_tips),
            error_mean_mm: (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / errs.len() as f64),
            error_median_mm: percentile(&errs, 50.0),
            error_p80_mm: percentile(&errs, 80.0),
            pairs_within_50mm: errs.len(),
        }
    }

    /// Fraction of truth tips paired within each threshold (mm).
    pub fn recall_curve(&self, thresholds: &[f64]) -> Vec<f64> {
        thresholds.iter().map(|&t| ratio(self.pair_mm.iter().filter(|&&d| d <= t).count(), self.truth_tips).unwrap_or(0.0)).collect()
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// Nearest-rank percentile of sorted values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted.get(rank.min(sorted.len()) - 1).copied()
}

#[derive(Debug, Clone, Serialize)]
pub struct TipReport {
    pub truth_tips: usize,
    pub output_tips: usize,
    pub true_positives: usize,
    pub recall: Option<f64>,
    pub precision: Option<f64>,
    pub error_mean_mm: Option<f64>,
    pub error_median_mm: Option<f64>,
    pub error_p80_mm: Option<f64>,
    pub pairs_within_50mm: usize,
}

/// Median and 99th percentile of a stage's times.
#[derive(Debug, Clone, Serialize)]
pub struct TimeStat {
    pub median_ms: f64,
    pub p99_ms: f64,
}

pub fn time_stat(ns: &[u64]) -> Option<TimeStat> {
    let mut v: Vec<f64> = ns.iter().map(|&n| n as f64 / 1e6).collect();
    v.sort_by(f64::total_cmp);
    Some(TimeStat { median_ms: percentile(&v, 50.0)?, p99_ms: percentile(&v, 99.0)? })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::HandTruth;
    use crate::hand::{FingerJoints, FINGERS};

    fn truth(tips: &[[f64; 3]], ext: [bool; 5]) -> FrameTruth {
        let mut joints = vec![None; 21];
        for (f, t) in tips.iter().enumerate() {
            joints[FINGERS[f].tip().index()] = Some(*t);
        }
        FrameTruth {
            frame: 0,
            t_ms: 0.0,
            hands: vec![HandTruth {
                id: 0,
                side: None,
                joints: Some(joints),
                extended: Some(ext),
                visible_tips: Some([true; 5]),
                letter: None,
            }],
        }
    }

    #[test]
    fn scores_by_least_total_distance_not_greedily() {
        // Truth at x = 0 and x = 12; outputs at 6 and 18. Greedy nearest-first would pair
        // (12, 6)... the least total pairs (0, 6) and (12, 18): two pairs at 6 mm, both TPs.
        let t = truth(&[[0.0, 0.0, 500.0], [12.0, 0.0, 500.0]], [true, true, false, false, false]);
        let mut s = TipScorer::default();
        s.add(&t, &[[6.0, 0.0, 500.0], [18.0, 0.0, 500.0]]);
        let r = s.report();
        assert_eq!(r.true_positives, 2);
        assert_eq!(r.recall, Some(1.0));
        assert_eq!(r.error_median_mm, Some(6.0));
    }

    #[test]
    fn folded_fingers_and_far_pairs_count_as_they_should() {
        let t = truth(&[[0.0, 0.0, 500.0], [40.0, 0.0, 500.0]], [true, false, false, false, false]);
        let mut s = TipScorer::default();
        // One output 30 mm off the only scored tip, one spurious output.
        s.add(&t, &[[30.0, 0.0, 500.0], [300.0, 0.0, 500.0]]);
        let r = s.report();
        assert_eq!((r.truth_tips, r.output_tips, r.true_positives), (1, 2, 0));
        assert_eq!(r.precision, Some(0.0));
        assert_eq!(r.pairs_within_50mm, 1);
        assert_eq!(s.recall_curve(&[10.0, 30.0]), vec![0.0, 1.0]);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(|x| x as f64).collect();
        assert_eq!(percentile(&v, 50.0), Some(5.0));
        assert_eq!(percentile(&v, 80.0), Some(8.0));
        assert_eq!(percentile(&v, 99.0), Some(10.0));
        assert_eq!(percentile(&[], 50.0), None);
    }
}

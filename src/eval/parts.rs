//! Scoring the hand-part forest and its letters inside the engine.
//!
//! Pixels: every pixel the engine labelled on a hand (`HandEstimate::parts`) whose truth
//! label is a hand part counts once; accuracy is the share whose part matches, with the
//! confusion counts `[truth][labelled]`. Letters (the spec's "accuracy over frames whose
//! truth has a letter"): each truth hand with a letter is paired with the output hand whose
//! palm is nearest, nearest pairs first; it is right when that hand reports the same
//! letter, wrong when it reports another, none, or no hand is left to pair.

use serde::Serialize;

use crate::depth::FrameTruth;
use crate::estimate::PartPixel;
use crate::forest::{LETTERS, PARTS};
use crate::hand::LETTERS as LETTER_CHARS;
use crate::track::TrackedHand;

/// Accumulates the engine's part labels against truth label images.
#[derive(Debug, Clone)]
pub struct PartScorer {
    /// `[truth][labelled]` pixel counts over parts 0..PARTS (row 0 stays empty).
    pub confusion: [[u64; PARTS]; PARTS],
}

impl Default for PartScorer {
    fn default() -> Self {
        PartScorer { confusion: [[0; PARTS]; PARTS] }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct PartReport {
    pub pixels: u64,
    pub accuracy: Option<f64>,
    /// Recall of each part 1..PARTS (`None` for a part the truth never shows).
    pub recall: Vec<Option<f64>>,
    pub confusion: Vec<Vec<u64>>,
}

impl PartScorer {
    /// One frame: `truth` is its label image, `parts` every hand's labelled pixels.
    pub fn add<'a>(&mut self, truth: &[u8], parts: impl IntoIterator<Item = &'a PartPixel>) {
        for p in parts {
            let Some(&t) = truth.get(p.pixel as usize) else { continue };
            if (1..PARTS as u8).contains(&t) && (p.part as usize) < PARTS {
                self.confusion[t as usize][p.part as usize] += 1;
            }
        }
    }

    /// Add another scorer's counts (pooling sequences).
    pub fn merge(&mut self, other: &PartScorer) {
        for (a, b) in self.confusion.iter_mut().flatten().zip(other.confusion.iter().flatten()) {
            *a += b;
        }
    }

    pub fn report(&self) -> PartReport {
        let pixels: u64 = self.confusion.iter().flatten().sum();
        let right: u64 = (0..PARTS).map(|c| self.confusion[c][c]).sum();
        let recall = (1..PARTS)
            .map(|c| {
                let n: u64 = self.confusion[c].iter().sum();
                (n > 0).then(|| self.confusion[c][c] as f64 / n as f64)
            })
            .collect();
        PartReport {
            pixels,
            accuracy: (pixels > 0).then(|| right as f64 / pixels as f64),
            recall,
            confusion: self.confusion.iter().map(|r| r.to_vec()).collect(),
        }
    }
}

/// Accumulates letter accuracy over frames whose truth has a letter.
#[derive(Debug, Clone)]
pub struct LetterScorer {
    /// `[truth][reported]`; the last column counts hands that reported no letter or went
    /// unpaired.
    pub confusion: [[u64; LETTERS + 1]; LETTERS],
    /// Truth hands with a letter outside the 24 static ones (J, Z, or unknown text).
    pub unknown: u64,
    taken: Vec<bool>,
}

impl Default for LetterScorer {
    fn default() -> Self {
        LetterScorer { confusion: [[0; LETTERS + 1]; LETTERS], unknown: 0, taken: Vec::new() }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct LetterReport {
    /// Truth hands showing a letter.
    pub hands: u64,
    pub accuracy: Option<f64>,
    /// Of them, those the tracker gave no letter (or no hand).
    pub unanswered: u64,
    /// Rows A..Y (the 24 static letters), columns the same and then "none".
    pub confusion: Vec<Vec<u64>>,
}

/// The truth hand's palm: the mean of the wrist and the four finger bases it knows.
fn truth_palm(joints: Option<&Vec<Option<[f64; 3]>>>) -> Option<[f64; 3]> {
    let j = joints?;
    let known: Vec<[f64; 3]> = [0, 5, 9, 13, 17].iter().filter_map(|&i| j.get(i).copied().flatten()).collect();
    (!known.is_empty()).then(|| {
        let n = known.len() as f64;
        [0, 1, 2].map(|a| known.iter().map(|p| p[a]).sum::<f64>() / n)
    })
}

impl LetterScorer {
    pub fn add(&mut self, truth: &FrameTruth, output: &[TrackedHand]) {
        self.taken.clear();
        self.taken.resize(output.len(), false);
        // Truth hands with a letter, each with its distance to every output hand.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (t, h) in truth.hands.iter().enumerate().filter(|(_, h)| h.letter.is_some()) {
            let palm = truth_palm(h.joints.as_ref());
            for (o, out) in output.iter().enumerate() {
                let d = palm.map_or(0.0, |p| (0..3).map(|a| (p[a] - out.palm_mm[a] as f64).powi(2)).sum::<f64>().sqrt());
                pairs.push((d, t, o));
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut paired: Vec<Option<usize>> = vec![None; truth.hands.len()];
        for (_, t, o) in pairs {
            if paired[t].is_none() && !self.taken[o] {
                paired[t] = Some(o);
                self.taken[o] = true;
            }
        }
        for (t, h) in truth.hands.iter().enumerate() {
            let Some(text) = &h.letter else { continue };
            let Some(row) = text.chars().next().and_then(|c| LETTER_CHARS.iter().position(|&l| l == c.to_ascii_uppercase())) else {
                self.unknown += 1;
                continue;
            };
            let said = paired[t].and_then(|o| output[o].letter).and_then(|l| LETTER_CHARS.iter().position(|&c| c == l.letter));
            self.confusion[row][said.unwrap_or(LETTERS)] += 1;
        }
    }

    /// Add another scorer's counts (pooling sequences).
    pub fn merge(&mut self, other: &LetterScorer) {
        for (a, b) in self.confusion.iter_mut().flatten().zip(other.confusion.iter().flatten()) {
            *a += b;
        }
        self.unknown += other.unknown;
    }

    pub fn report(&self) -> LetterReport {
        let hands: u64 = self.confusion.iter().flatten().sum::<u64>() + self.unknown;
        let right: u64 = (0..LETTERS).map(|c| self.confusion[c][c]).sum();
        LetterReport {
            hands,
            accuracy: (hands > 0).then(|| right as f64 / hands as f64),
            unanswered: self.confusion.iter().map(|r| r[LETTERS]).sum(),
            confusion: self.confusion.iter().map(|r| r.to_vec()).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::HandTruth;
    use crate::estimate::Letter;

    fn truth_hand(letter: Option<&str>, palm: [f64; 3]) -> HandTruth {
        let mut joints = vec![None; 21];
        joints[9] = Some(palm);
        HandTruth { id: 0, side: None, joints: Some(joints), extended: None, visible_tips: None, letter: letter.map(String::from) }
    }

    fn out_hand(letter: Option<char>, palm: [f32; 3]) -> TrackedHand {
        TrackedHand { palm_mm: palm, letter: letter.map(|letter| Letter { letter, confidence: 0.9 }), ..Default::default() }
    }

    #[test]
    fn letters_are_scored_on_the_nearest_hand_and_missing_answers_count_wrong() {
        let mut s = LetterScorer::default();
        let truth = FrameTruth {
            frame: 0,
            t_ms: 0.0,
            hands: vec![truth_hand(Some("B"), [0.0, 0.0, 500.0]), truth_hand(Some("L"), [200.0, 0.0, 500.0])],
        };
        // The hand near B says B; the one near L says nothing.
        s.add(&truth, &[out_hand(None, [190.0, 0.0, 500.0]), out_hand(Some('B'), [10.0, 0.0, 500.0])]);
        // A frame where the only hand says A for a truth of B.
        let one = FrameTruth { frame: 1, t_ms: 33.0, hands: vec![truth_hand(Some("B"), [0.0, 0.0, 500.0])] };
        s.add(&one, &[out_hand(Some('A'), [0.0, 0.0, 500.0])]);
        // No output hand at all.
        s.add(&one, &[]);
        let r = s.report();
        assert_eq!((r.hands, r.unanswered), (4, 2));
        assert_eq!(r.accuracy, Some(0.25));
        assert_eq!(r.confusion[1][0], 1, "B read as A");
    }

    #[test]
    fn pixels_count_only_where_the_truth_is_a_hand_part() {
        let mut s = PartScorer::default();
        let truth = [0u8, 2, 2, 7, 7];
        let parts = [
            PartPixel { pixel: 0, part: 2 },
            PartPixel { pixel: 1, part: 2 },
            PartPixel { pixel: 3, part: 6 },
            PartPixel { pixel: 9, part: 2 },
        ];
        s.add(&truth, &parts);
        let r = s.report();
        assert_eq!((r.pixels, r.accuracy), (2, Some(0.5)));
        assert_eq!(r.recall[1], Some(1.0));
        assert_eq!(r.recall[6], Some(0.0));
    }
}

//! Training the forest (thesis section 4.1.2).
//!
//! - Each tree sees a bootstrap sample of the training frames (bagging) and, from each of its
//!   frames, a class-balanced draw of pixels: as many of each part as the frame can give, up
//!   to an equal share.
//! - A node tries `candidates` random offset pairs within `radius` and `thresholds` random
//!   thresholds each (taken from the responses of random samples), and keeps the split of
//!   the largest information gain over the Shannon entropy of the part labels (equation 4.3).
//! - Growth is depth first, to `max_depth` or until a node holds fewer than `min_samples`
//!   pixels or its best gain is below `min_gain`.
//! - Leaves are re-estimated out of bag: the pixels of the frames the tree did not see, all
//!   of them on a lattice, set its leaves' part histograms (a leaf fewer than five such
//!   pixels reach keeps its training one).
//! - Candidates are scored in parallel (rayon); every draw comes from the tree's own seeded
//!   generator, so a forest is reproducible from its seed whatever the thread count.

use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::{Forest, Image, Node, LEAF_BYTES, LETTERS, PARTS};

/// One training image: depth on the hand only (zero elsewhere), its part labels and the
/// letter the hand shows.
#[derive(Debug, Clone)]
pub struct TrainFrame {
    pub width: usize,
    pub height: usize,
    pub depth: Vec<u16>,
    pub labels: Vec<u8>,
    /// Index into `hand::LETTERS`.
    pub letter: Option<u8>,
    pub fx: f32,
    pub fy: f32,
}

impl TrainFrame {
    pub fn image(&self) -> Image<'_> {
        Image { depth: &self.depth, width: self.width, height: self.height, scale_mm: 1.0, fx: self.fx, fy: self.fy, far_mm: f32::INFINITY }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainConfig {
    pub trees: usize,
    pub max_depth: usize,
    pub candidates: usize,
    pub thresholds: usize,
    /// Largest probe offset, mm across the hand (the thesis's best 60 pixel·metres at the
    /// Kinect's focal length).
    pub radius_mm: f32,
    /// Pixels drawn from each frame.
    pub pixels_per_frame: usize,
    pub min_samples: usize,
    pub min_gain: f64,
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            trees: 3,
            max_depth: 20,
            candidates: 400,
            thresholds: 12,
            radius_mm: 100.0,
            pixels_per_frame: 600,
            min_samples: 16,
            min_gain: 0.005,
            seed: 1,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    frame: u32,
    pixel: u32,
    part: u8,
    letter: u8,
}

const NO_LETTER: u8 = u8::MAX;

/// Train a forest on `frames`; `progress` is told of each finished tree.
pub fn train(frames: &[TrainFrame], cfg: &TrainConfig, progress: &(dyn Fn(usize) + Sync)) -> Forest {
    let mut forest = Forest { roots: Vec::new(), nodes: Vec::new(), leaves: Vec::new(), calibration: None };
    for t in 0..cfg.trees {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(cfg.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (t as u64 + 1));
        let n = frames.len();
        let mut in_bag = vec![false; n];
        let bag: Vec<usize> = (0..n)
            .map(|_| {
                let f = rng.random_range(0..n);
                in_bag[f] = true;
                f
            })
            .collect();
        let mut samples = Vec::new();
        for &f in &bag {
            draw(frames, f, cfg.pixels_per_frame, &mut rng, &mut samples);
        }
        let root = forest.nodes.len() as u32;
        forest.roots.push(root);
        let mut grower = Grower { frames, cfg, rng, forest: &mut forest };
        grower.grow(&mut samples, 0);
        let oob: Vec<usize> = (0..n).filter(|&f| !in_bag[f]).collect();
        re_estimate(frames, &oob, t, &mut forest);
        progress(t + 1);
    }
    forest
}

/// Up to `count` pixels of frame `f`, an equal share per part present.
fn draw(frames: &[TrainFrame], f: usize, count: usize, rng: &mut impl Rng, out: &mut Vec<Sample>) {
    let fr = &frames[f];
    let mut by_part: [Vec<u32>; PARTS] = Default::default();
    for (i, (&l, &z)) in fr.labels.iter().zip(&fr.depth).enumerate() {
        if (1..PARTS as u8).contains(&l) && z != 0 {
            by_part[l as usize].push(i as u32);
        }
    }
    let present = by_part.iter().filter(|p| !p.is_empty()).count().max(1);
    let share = count.div_ceil(present);
    let letter = fr.letter.unwrap_or(NO_LETTER);
    for (part, pixels) in by_part.iter().enumerate() {
        for _ in 0..share.min(pixels.len()) {
            let pixel = pixels[rng.random_range(0..pixels.len())];
            out.push(Sample { frame: f as u32, pixel, part: part as u8, letter });
        }
    }
}

struct Grower<'a> {
    frames: &'a [TrainFrame],
    cfg: &'a TrainConfig,
    rng: rand_pcg::Pcg64Mcg,
    forest: &'a mut Forest,
}

/// A split being tried.
#[derive(Clone, Copy)]
struct Split {
    offsets: [i16; 4],
    threshold: f32,
    gain: f64,
    /// The candidate's draw order: of equal gains the first drawn wins, whatever thread
    /// scored it, so a forest repeats from its seed.
    candidate: usize,
}

impl Split {
    fn better(self, other: Split) -> Split {
        if other.gain > self.gain || (other.gain == self.gain && other.candidate < self.candidate) {
            other
        } else {
            self
        }
    }
}

impl Grower<'_> {
    fn response(&self, s: &Sample, offsets: &[i16; 4]) -> f32 {
        let img = self.frames[s.frame as usize].image();
        match img.at(s.pixel as usize) {
            Some((u, v, scale)) => img.response(u, v, scale, offsets),
            None => 0.0,
        }
    }

    /// Grow the subtree over `samples` (reordered in place); returns its root's index.
    fn grow(&mut self, samples: &mut [Sample], depth: usize) -> u32 {
        let index = self.forest.nodes.len() as u32;
        let counts = histogram(samples);
        let pure = counts.iter().filter(|&&c| c > 0).count() <= 1;
        let split = if depth >= self.cfg.max_depth || samples.len() < self.cfg.min_samples || pure {
            None
        } else {
            self.best_split(samples, &counts).filter(|s| s.gain >= self.cfg.min_gain)
        };
        let Some(split) = split else {
            self.make_leaf(samples);
            return index;
        };
        // Partition: left (response < threshold) first.
        let mut k = 0;
        for i in 0..samples.len() {
            if self.response(&samples[i], &split.offsets) < split.threshold {
                samples.swap(i, k);
                k += 1;
            }
        }
        if k == 0 || k == samples.len() {
            self.make_leaf(samples);
            return index;
        }
        self.forest.nodes.push(Node { offsets: split.offsets, threshold: split.threshold, next: 0 });
        let (left, right) = samples.split_at_mut(k);
        self.grow(left, depth + 1);
        let r = self.grow(right, depth + 1);
        self.forest.nodes[index as usize].next = r;
        index
    }

    fn best_split(&mut self, samples: &[Sample], counts: &[u32; PARTS]) -> Option<Split> {
        let r = self.cfg.radius_mm;
        // Uniform over the disc of radius `r`, in whole millimetres.
        let mut offset = || {
            let (a, d) = (self.rng.random_range(0.0..std::f32::consts::TAU), r * self.rng.random::<f32>().sqrt());
            [(d * a.cos()).round() as i16, (d * a.sin()).round() as i16]
        };
        let cands: Vec<[i16; 4]> = (0..self.cfg.candidates)
            .map(|_| {
                let (u, v) = (offset(), offset());
                [u[0], u[1], v[0], v[1]]
            })
            .collect();
        // Threshold draws: random samples whose responses set each candidate's thresholds.
        let picks: Vec<usize> = (0..self.cfg.candidates * self.cfg.thresholds).map(|_| self.rng.random_range(0..samples.len())).collect();
        let parent = entropy(counts, samples.len() as u32);
        let this = &*self;
        cands
            .par_iter()
            .enumerate()
            .map(|(c, offsets)| {
                // The candidate's thresholds, sorted; one pass bins every sample by the first
                // threshold above its response, then running sums give each split's left side.
                let mut thresholds: Vec<f32> =
                    (0..this.cfg.thresholds).map(|k| this.response(&samples[picks[c * this.cfg.thresholds + k]], offsets)).collect();
                thresholds.sort_by(f32::total_cmp);
                thresholds.dedup();
                let mut bins = vec![[0u32; PARTS]; thresholds.len() + 1];
                for s in samples {
                    let x = this.response(s, offsets);
                    bins[thresholds.partition_point(|&t| t <= x)][s.part as usize] += 1;
                }
                let mut best: Option<Split> = None;
                let mut left = [0u32; PARTS];
                let n = samples.len() as f64;
                for (k, &threshold) in thresholds.iter().enumerate() {
                    // Samples with response < threshold: the bins before this threshold's.
                    for (l, b) in left.iter_mut().zip(&bins[k]) {
                        *l += b;
                    }
                    let nl: u32 = left.iter().sum();
                    let nr = samples.len() as u32 - nl;
                    if nl == 0 || nr == 0 {
                        continue;
                    }
                    let gain = parent - split_entropy(counts, &left, n);
                    if best.is_none_or(|b| gain > b.gain) {
                        best = Some(Split { offsets: *offsets, threshold, gain, candidate: c });
                    }
                }
                best
            })
            .reduce(
                || None,
                |a, b| match (a, b) {
                    (Some(x), Some(y)) => Some(x.better(y)),
                    (x, y) => x.or(y),
                },
            )
    }

    fn make_leaf(&mut self, samples: &[Sample]) {
        let leaf = self.forest.leaves() as u32;
        self.forest.nodes.push(Node::leaf(leaf));
        let (parts, letters) = leaf_tables(samples.iter().map(|s| (s.part, s.letter)));
        self.forest.leaves.extend_from_slice(&parts);
        self.forest.leaves.extend_from_slice(&letters);
    }
}

/// Normalised part and letter histograms of the (part, letter) pairs, × 255 and rounded.
fn leaf_tables(pairs: impl Iterator<Item = (u8, u8)>) -> ([u8; PARTS], [u8; LETTERS]) {
    let (mut p, mut l, mut n) = ([0.0f32; PARTS], [0.0f32; LETTERS], 0.0f32);
    for (part, letter) in pairs {
        p[part as usize] += 1.0;
        if (letter as usize) < LETTERS {
            l[letter as usize] += 1.0;
        }
        n += 1.0;
    }
    let q = |x: f32| if n > 0.0 { (255.0 * x / n).round() as u8 } else { 0 };
    (p.map(q), l.map(q))
}

/// The weighted entropy of the two sides of a split of `all` (of `n` samples) whose left side
/// holds `left`: `Σ |S_p|/|S| H(S_p)` of equation 4.3.
fn split_entropy<const K: usize>(all: &[u32; K], left: &[u32; K], n: f64) -> f64 {
    let mut right = *all;
    for (r, l) in right.iter_mut().zip(left) {
        *r -= l;
    }
    let (nl, nr) = (left.iter().sum::<u32>(), right.iter().sum::<u32>());
    if n <= 0.0 {
        return 0.0;
    }
    (nl as f64 / n) * entropy(left, nl) + (nr as f64 / n) * entropy(&right, nr)
}

fn histogram(samples: &[Sample]) -> [u32; PARTS] {
    let mut h = [0u32; PARTS];
    for s in samples {
        h[s.part as usize] += 1;
    }
    h
}

fn entropy<const K: usize>(counts: &[u32; K], n: u32) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let n = n as f64;
    counts.iter().filter(|&&c| c > 0).map(|&c| c as f64 / n).map(|p| -p * p.log2()).sum()
}

/// Set tree `t`'s leaf histograms from the pixels of the frames `oob` it was not grown on:
/// every hand pixel on a lattice (about `OOB_PIXELS` a frame), so the histograms carry the
/// parts' true frequencies that the class-balanced draw for growing left out.
fn re_estimate(frames: &[TrainFrame], oob: &[usize], t: usize, forest: &mut Forest) {
    const OOB_PIXELS: usize = 3000;
    let mut samples = Vec::new();
    for &f in oob {
        let fr = &frames[f];
        let hand: Vec<u32> = (0..fr.labels.len() as u32)
            .filter(|&i| (1..PARTS as u8).contains(&fr.labels[i as usize]) && fr.depth[i as usize] != 0)
            .collect();
        let stride = hand.len().div_ceil(OOB_PIXELS).max(1);
        let letter = fr.letter.unwrap_or(NO_LETTER);
        samples.extend(hand.iter().step_by(stride).map(|&pixel| Sample {
            frame: f as u32,
            pixel,
            part: fr.labels[pixel as usize],
            letter,
        }));
    }
    let mut reached: Vec<Vec<(u8, u8)>> = Vec::new();
    let first_leaf = forest.nodes[forest.roots[t] as usize..].iter().filter_map(Node::leaf_index).min().unwrap_or(0);
    let leaves = forest.leaves() - first_leaf;
    reached.resize(leaves, Vec::new());
    for s in &samples {
        let img = frames[s.frame as usize].image();
        if let Some((u, v, scale)) = img.at(s.pixel as usize) {
            let l = forest.leaf(t, &img.raw(), u, v, scale);
            reached[l - first_leaf].push((s.part, s.letter));
        }
    }
    for (k, pairs) in reached.iter().enumerate().filter(|(_, p)| p.len() >= 5) {
        let (p, l) = leaf_tables(pairs.iter().copied());
        let at = first_leaf + k;
        let leaf = &mut forest.leaves[at * LEAF_BYTES..(at + 1) * LEAF_BYTES];
        leaf[..PARTS].copy_from_slice(&p);
        leaf[PARTS..].copy_from_slice(&l);
    }
}

/// Pixel accuracy of `forest` over `frames` (hand pixels with a part label), and the
/// confusion counts `[truth][predicted]`.
pub fn evaluate(forest: &Forest, frames: &[TrainFrame]) -> (f64, Vec<[u64; PARTS]>) {
    let mut confusion = vec![[0u64; PARTS]; PARTS];
    let mut out = Vec::new();
    for fr in frames {
        out.clear();
        out.resize(fr.depth.len(), 0);
        forest.label(&fr.image(), &mut out);
        for ((&t, &p), &z) in fr.labels.iter().zip(&out).zip(&fr.depth) {
            if (1..PARTS as u8).contains(&t) && z != 0 {
                confusion[t as usize][p as usize] += 1;
            }
        }
    }
    let right: u64 = (0..PARTS).map(|i| confusion[i][i]).sum();
    let all: u64 = confusion.iter().flatten().sum();
    (right as f64 / all.max(1) as f64, confusion)
}

/// Letter accuracy of `forest` over the `frames` that show a letter (each hand's pixels vote
/// once), and the confusion counts `[truth][voted]` (a frame without a vote counts nowhere
/// but in the total).
pub fn evaluate_letters(forest: &Forest, frames: &[TrainFrame]) -> (f64, usize, Vec<[u64; LETTERS]>) {
    let mut confusion = vec![[0u64; LETTERS]; LETTERS];
    let mut n = 0;
    for fr in frames {
        let Some(truth) = fr.letter else { continue };
        n += 1;
        if let Some((got, _)) = forest.letter(&fr.image()) {
            confusion[truth as usize][got] += 1;
        }
    }
    let right: u64 = (0..LETTERS).map(|i| confusion[i][i]).sum();
    (right as f64 / n.max(1) as f64, n, confusion)
}

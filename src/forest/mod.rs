//! The hand-part forest (thesis chapter 4): a randomised decision forest that labels every
//! hand pixel with one of the spec's 18 parts, from depth alone.
//!
//! Features (equation 4.1): the depth difference between two probes at offsets `u` and `v`
//! from the pixel, each scaled by the inverse of the pixel's depth, so a feature covers the
//! same part of the hand at any distance. Offsets are millimetres across the hand at the
//! pixel's depth (a probe `u` lands `u·f / d` pixels away at depth `d` mm with focal length
//! `f`), so one forest serves cameras of any resolution; the thesis's 60 pixel·metres at the
//! Kinect's 575 px focal length is about 100 mm. A probe outside the image or off the hand
//! reads as background, `BACKGROUND_MM`.
//!
//! Layout: every tree's nodes in one flat array, depth first, so a node's left child is the
//! next node and only the right child's index is stored; leaves index a flat table of part
//! probabilities (and of letter votes). Classifying a pixel reads `2·depth` probes per tree
//! and allocates nothing.
//!
//! Files: [`Forest::to_bytes`] and [`Forest::from_bytes`] round-trip bit for bit; a file with
//! a wrong magic, an unknown version, a truncated body or a failed checksum is refused with
//! an error naming what is wrong.

pub mod data;
pub mod train;

use thiserror::Error;

/// Parts of the spec's label table: 1 forearm, 2 palm, 3-17 three per digit.
pub const PARTS: usize = 18;
/// The 24 static letters (`hand::LETTERS`).
pub const LETTERS: usize = 24;
/// What a probe off the hand reads (mm): far behind anything a hand can be.
pub const BACKGROUND_MM: f32 = 10_000.0;
/// No leaf: the node splits.
const INTERNAL: u32 = u32::MAX;

const MAGIC: &[u8; 8] = b"TLFOREST";
const VERSION: u32 = 1;

/// One split node or leaf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Probe offsets (mm at the pixel's depth): `[u_x, u_y, v_x, v_y]`.
    pub offsets: [f32; 4],
    /// Go left when the response is below this (mm).
    pub threshold: f32,
    /// Index of the right child (the left child is the next node).
    pub right: u32,
    /// Index into the leaf tables, or `INTERNAL`.
    pub leaf: u32,
}

/// A trained forest.
#[derive(Debug, Clone, PartialEq)]
pub struct Forest {
    /// Where each tree's root lies in `nodes`.
    pub roots: Vec<u32>,
    pub nodes: Vec<Node>,
    /// `PARTS` probabilities per leaf (index 0, background, stays 0).
    pub parts: Vec<f32>,
    /// `LETTERS` votes per leaf: how often a training pixel that reached the leaf came from a
    /// hand showing each letter, normalised over the leaf's pixels (letter or none).
    pub letters: Vec<f32>,
}

#[derive(Debug, Error)]
pub enum ForestError {
    #[error("{0}: not a touchless forest (bad magic)")]
    Magic(String),
    #[error("{0}: forest file version {1}, this build reads version {VERSION}")]
    Version(String, u32),
    #[error("{0}: truncated forest file ({1} bytes)")]
    Truncated(String, usize),
    #[error("{0}: corrupt forest file (checksum mismatch)")]
    Checksum(String),
    #[error("{0}: corrupt forest file ({1})")]
    Invalid(String, String),
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
}

/// A depth image the forest reads: millimetres per raw unit, zero where nothing is (or where
/// the pixel is not on the hand).
#[derive(Clone, Copy)]
pub struct Image<'a> {
    pub depth: &'a [u16],
    pub width: usize,
    pub height: usize,
    pub scale_mm: f32,
    /// Focal lengths (px).
    pub fx: f32,
    pub fy: f32,
}

impl Image<'_> {
    #[inline]
    fn probe(&self, u: i32, v: i32) -> f32 {
        if u < 0 || v < 0 || u as usize >= self.width || v as usize >= self.height {
            return BACKGROUND_MM;
        }
        let z = self.depth[v as usize * self.width + u as usize];
        if z == 0 {
            BACKGROUND_MM
        } else {
            z as f32 * self.scale_mm
        }
    }

    /// Equation 4.1 at pixel (`u`, `v`) of depth `d_mm`.
    #[inline]
    pub fn response(&self, u: i32, v: i32, d_mm: f32, offsets: &[f32; 4]) -> f32 {
        let (sx, sy) = (self.fx / d_mm, self.fy / d_mm);
        let a = self.probe(u + (offsets[0] * sx).round() as i32, v + (offsets[1] * sy).round() as i32);
        let b = self.probe(u + (offsets[2] * sx).round() as i32, v + (offsets[3] * sy).round() as i32);
        a - b
    }
}

impl Forest {
    pub fn trees(&self) -> usize {
        self.roots.len()
    }

    /// The leaf tree `t` sends pixel (`u`, `v`) to.
    #[inline]
    fn leaf(&self, t: usize, img: &Image, u: i32, v: i32, d_mm: f32) -> usize {
        let mut i = self.roots[t] as usize;
        loop {
            let n = &self.nodes[i];
            if n.leaf != INTERNAL {
                return n.leaf as usize;
            }
            i = if img.response(u, v, d_mm, &n.offsets) < n.threshold { i + 1 } else { n.right as usize };
        }
    }

    /// The part probabilities of pixel `i`, averaged over the trees, into `out`; `false` for a
    /// pixel without depth.
    pub fn probabilities(&self, img: &Image, i: usize, out: &mut [f32; PARTS]) -> bool {
        *out = [0.0; PARTS];
        let z = img.depth[i];
        if z == 0 || self.roots.is_empty() {
            return false;
        }
        let (u, v, d) = ((i % img.width) as i32, (i / img.width) as i32, z as f32 * img.scale_mm);
        let w = 1.0 / self.trees() as f32;
        for t in 0..self.trees() {
            let l = self.leaf(t, img, u, v, d);
            for (o, p) in out.iter_mut().zip(&self.parts[l * PARTS..(l + 1) * PARTS]) {
                *o += p * w;
            }
        }
        true
    }

    /// Label every pixel with depth (equation 4.5); 0 where there is none.
    pub fn label(&self, img: &Image, out: &mut [u8]) {
        let mut p = [0.0; PARTS];
        for (i, o) in out.iter_mut().enumerate().take(img.depth.len()) {
            *o = if self.probabilities(img, i, &mut p) { argmax(&p) as u8 } else { 0 };
        }
    }

    /// Label only `pixels` (indices into the image), writing `out[k]` for `pixels[k]`.
    pub fn label_pixels(&self, img: &Image, pixels: &[u32], out: &mut [u8]) {
        let mut p = [0.0; PARTS];
        for (o, &i) in out.iter_mut().zip(pixels) {
            *o = if self.probabilities(img, i as usize, &mut p) { argmax(&p) as u8 } else { 0 };
        }
    }

    /// Every hand pixel votes with its leaves' letter histograms (section 4.4.1): the letter
    /// with the most votes and its share of all the votes, or `None` for a hand without
    /// depth or whose leaves hold no letter.
    pub fn letter(&self, img: &Image) -> Option<(usize, f32)> {
        let mut votes = [0.0f32; LETTERS];
        for (i, &z) in img.depth.iter().enumerate() {
            if z == 0 {
                continue;
            }
            let (u, v, d) = ((i % img.width) as i32, (i / img.width) as i32, z as f32 * img.scale_mm);
            for t in 0..self.trees() {
                let l = self.leaf(t, img, u, v, d);
                for (o, p) in votes.iter_mut().zip(&self.letters[l * LETTERS..(l + 1) * LETTERS]) {
                    *o += p;
                }
            }
        }
        let total: f32 = votes.iter().sum();
        (total > 0.0).then(|| {
            let best = argmax(&votes);
            (best, votes[best] / total)
        })
    }

    /// The file's bytes: magic, version, counts, then the nodes and the leaf tables, all
    /// little-endian, then an FNV-1a checksum of everything before it.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(32 + self.nodes.len() * 28 + (self.parts.len() + self.letters.len()) * 4);
        b.extend_from_slice(MAGIC);
        for x in [VERSION, PARTS as u32, LETTERS as u32, self.roots.len() as u32, self.nodes.len() as u32] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&((self.parts.len() / PARTS) as u32).to_le_bytes());
        for r in &self.roots {
            b.extend_from_slice(&r.to_le_bytes());
        }
        for n in &self.nodes {
            for o in n.offsets {
                b.extend_from_slice(&o.to_le_bytes());
            }
            b.extend_from_slice(&n.threshold.to_le_bytes());
            b.extend_from_slice(&n.right.to_le_bytes());
            b.extend_from_slice(&n.leaf.to_le_bytes());
        }
        for x in self.parts.iter().chain(&self.letters) {
            b.extend_from_slice(&x.to_le_bytes());
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Read a forest written by [`Forest::to_bytes`]; `name` names the file in errors.
    pub fn from_bytes(name: &str, b: &[u8]) -> Result<Forest, ForestError> {
        let n = name.to_string();
        if b.len() < MAGIC.len() || &b[..MAGIC.len()] != MAGIC {
            return Err(ForestError::Magic(n));
        }
        let mut r = Reader { b, at: MAGIC.len(), name: &n };
        let version = r.u32()?;
        if version != VERSION {
            return Err(ForestError::Version(n, version));
        }
        let (parts, letters, trees, nodes, leaves) = (r.u32()?, r.u32()?, r.u32()? as usize, r.u32()? as usize, r.u32()? as usize);
        if parts as usize != PARTS || letters as usize != LETTERS {
            return Err(ForestError::Invalid(n, format!("{parts} parts and {letters} letters, not {PARTS} and {LETTERS}")));
        }
        let body = trees * 4 + nodes * 28 + leaves * (PARTS + LETTERS) * 4;
        if b.len() != r.at + body + 8 {
            return Err(ForestError::Truncated(n, b.len()));
        }
        let stored = u64::from_le_bytes(b[b.len() - 8..].try_into().map_err(|_| ForestError::Truncated(n.clone(), b.len()))?);
        if fnv1a(&b[..b.len() - 8]) != stored {
            return Err(ForestError::Checksum(n));
        }
        let roots = (0..trees).map(|_| r.u32()).collect::<Result<Vec<_>, _>>()?;
        let mut ns = Vec::with_capacity(nodes);
        for _ in 0..nodes {
            let offsets = [r.f32()?, r.f32()?, r.f32()?, r.f32()?];
            ns.push(Node { offsets, threshold: r.f32()?, right: r.u32()?, leaf: r.u32()? });
        }
        let parts = (0..leaves * PARTS).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
        let letters = (0..leaves * LETTERS).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
        let f = Forest { roots, nodes: ns, parts, letters };
        f.check().map_err(|e| ForestError::Invalid(n, e))?;
        Ok(f)
    }

    pub fn load(path: &std::path::Path) -> Result<Forest, ForestError> {
        let name = path.display().to_string();
        let b = std::fs::read(path).map_err(|e| ForestError::Io(name.clone(), e))?;
        Forest::from_bytes(&name, &b)
    }

    /// Every tree reaches only leaves: indices in range, children after their parents (so no
    /// walk can loop), offsets and thresholds finite.
    fn check(&self) -> Result<(), String> {
        let leaves = self.parts.len() / PARTS;
        for &r in &self.roots {
            if r as usize >= self.nodes.len() {
                return Err(format!("a root at node {r} of {}", self.nodes.len()));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if !(n.offsets.iter().all(|x| x.is_finite()) && n.threshold.is_finite()) {
                return Err(format!("node {i} is not finite"));
            }
            if n.leaf == INTERNAL {
                if i + 1 >= self.nodes.len() || n.right as usize <= i + 1 || n.right as usize >= self.nodes.len() {
                    return Err(format!("node {i} has children out of order"));
                }
            } else if n.leaf as usize >= leaves {
                return Err(format!("node {i} names leaf {} of {leaves}", n.leaf));
            }
        }
        Ok(())
    }
}

fn argmax(p: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in p.iter().enumerate() {
        if x > p[best] {
            best = i;
        }
    }
    best
}

fn fnv1a(b: &[u8]) -> u64 {
    b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| (h ^ x as u64).wrapping_mul(0x100_0000_01b3))
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    name: &'a str,
}

impl Reader<'_> {
    fn u32(&mut self) -> Result<u32, ForestError> {
        let s = self.b.get(self.at..self.at + 4).ok_or_else(|| ForestError::Truncated(self.name.to_string(), self.b.len()))?;
        self.at += 4;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn f32(&mut self) -> Result<f32, ForestError> {
        self.u32().map(f32::from_bits)
    }
}

#[cfg(test)]
mod tests {
    use super::train::{evaluate, train, TrainConfig};
    use super::*;

    fn small() -> (Forest, Vec<train::TrainFrame>) {
        let fams = ["arm-bottom", "torso-far", "letters", "no-torso"];
        let frames = data::render(&fams, 120, 11).expect("render");
        let cfg = TrainConfig { trees: 2, max_depth: 14, candidates: 100, thresholds: 8, pixels_per_frame: 300, ..Default::default() };
        (train(&frames, &cfg, &|_| {}), frames)
    }

    /// A small forest trained on a few scenes labels the parts of frames it never saw better
    /// than always answering the commonest part (the forearm), and recalls the parts on
    /// average at over three times chance (1 in 17).
    #[test]
    fn a_small_forest_beats_chance_on_frames_held_apart() {
        let (forest, _) = small();
        let test = data::render(&["arm-bottom", "torso-far", "letters", "no-torso"], 24, 12_345).expect("render");
        let (acc, confusion) = evaluate(&forest, &test);
        let totals: Vec<u64> = confusion.iter().map(|r| r.iter().sum()).collect();
        let commonest = *totals.iter().max().unwrap_or(&0) as f64 / totals.iter().sum::<u64>().max(1) as f64;
        // The mean over the parts of each part's recall: chance is 1 in 17.
        let recalls: Vec<f64> = (1..PARTS).filter(|&c| totals[c] > 0).map(|c| confusion[c][c] as f64 / totals[c] as f64).collect();
        let balanced = recalls.iter().sum::<f64>() / recalls.len().max(1) as f64;
        eprintln!("pixel accuracy {acc:.3} (commonest part {commonest:.3}), mean part recall {balanced:.3}, {} nodes", forest.nodes.len());
        assert!(acc > commonest, "accuracy {acc:.3} against always answering the commonest part, {commonest:.3}");
        assert!(balanced > 3.0 / 17.0, "mean part recall {balanced:.3} against chance, {:.3}", 1.0 / 17.0);
    }

    /// The same seed trains the same forest, whatever the threads did.
    #[test]
    fn a_forest_repeats_from_its_seed() {
        let frames = data::render(&["letters"], 20, 3).expect("render");
        let cfg = TrainConfig { trees: 1, max_depth: 8, candidates: 40, pixels_per_frame: 200, ..Default::default() };
        let a = train(&frames, &cfg, &|_| {});
        assert_eq!(a, train(&frames, &cfg, &|_| {}));
        assert_ne!(a, train(&frames, &TrainConfig { seed: 2, ..cfg }, &|_| {}));
    }

    #[test]
    fn forest_files_round_trip_and_damaged_ones_are_refused() {
        let (forest, _) = small();
        let b = forest.to_bytes();
        let back = Forest::from_bytes("f", &b).expect("reads");
        assert_eq!(back, forest);
        assert_eq!(back.to_bytes(), b, "bit for bit");
        let e = Forest::from_bytes("model.bin", &b[..b.len() / 2]).expect_err("truncated");
        assert!(e.to_string().contains("model.bin") && e.to_string().contains("truncated"), "{e}");
        let mut flipped = b.clone();
        flipped[40] ^= 1;
        let e = Forest::from_bytes("model.bin", &flipped).expect_err("corrupt");
        assert!(e.to_string().contains("checksum"), "{e}");
        let e = Forest::from_bytes("x.png", b"\x89PNG\r\n\x1a\n....").expect_err("not a forest");
        assert!(e.to_string().contains("not a touchless forest"), "{e}");
        let mut v2 = b.clone();
        v2[8] = 9;
        assert!(Forest::from_bytes("f", &v2).expect_err("version").to_string().contains("version 9"));
    }
}

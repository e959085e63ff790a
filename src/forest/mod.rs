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
//! Layout: every tree's nodes in one flat array of 16-byte nodes, depth first, so a node's
//! left child is the next node and only the right child's index is stored; a leaf's index
//! word points into flat tables of part probabilities and letter votes, one byte each
//! (probability × 255). Classifying a pixel reads `2·depth` probes per tree and allocates
//! nothing.
//!
//! Files: [`Forest::to_bytes`] and [`Forest::from_bytes`] round-trip bit for bit; a file with
//! a wrong magic, an unknown version, a truncated body or a failed checksum is refused with
//! an error naming what is wrong. Version 3 adds the letter calibration (`calibrate`);
//! version 2 files, without it, still load.

pub mod calibrate;
pub mod data;
pub mod stage;
pub mod train;

use thiserror::Error;

/// Parts of the spec's label table: 1 forearm, 2 palm, 3-17 three per digit.
pub const PARTS: usize = 18;
/// The 24 static letters (`hand::LETTERS`).
pub const LETTERS: usize = 24;
/// What a probe off the hand reads (mm): far behind anything a hand can be.
pub const BACKGROUND_MM: f32 = 10_000.0;
/// A node's `next` with this bit set is a leaf; the other bits index the leaf tables.
const LEAF: u32 = 1 << 31;
/// A leaf's tables in memory: its parts, then its letters.
pub const LEAF_BYTES: usize = PARTS + LETTERS;
/// A node's size in a file.
const NODE_BYTES: usize = 16;

const MAGIC: &[u8; 8] = b"TLFOREST";
const VERSION: u32 = 3;
/// The oldest version this build reads (no letter calibration).
const OLDEST_VERSION: u32 = 2;

/// One split node or leaf: 16 bytes, four to a cache line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Probe offsets, whole millimetres at the pixel's depth: `[u_x, u_y, v_x, v_y]`.
    pub offsets: [i16; 4],
    /// Go left when the response is below this (mm).
    pub threshold: f32,
    /// A split: the index of its right child (the left child is the next node). A leaf:
    /// `LEAF` and its index into the leaf tables.
    pub next: u32,
}

impl Node {
    pub fn leaf(index: u32) -> Node {
        Node { offsets: [0; 4], threshold: 0.0, next: LEAF | index }
    }

    /// The leaf's index into the tables, or `None` for a split.
    #[inline]
    pub fn leaf_index(&self) -> Option<usize> {
        (self.next & LEAF != 0).then_some((self.next & !LEAF) as usize)
    }
}

/// A trained forest.
#[derive(Debug, Clone, PartialEq)]
pub struct Forest {
    /// Where each tree's root lies in `nodes`.
    pub roots: Vec<u32>,
    pub nodes: Vec<Node>,
    /// Per leaf, `LEAF_BYTES` bytes: `PARTS` part probabilities × 255 (index 0, background,
    /// stays 0), then `LETTERS` letter votes × 255 (how often a training pixel that reached
    /// the leaf came from a hand showing each letter, over all the leaf's pixels, letter or
    /// none). One leaf's tables are adjacent, so a pixel's walk ends in one cache line or two.
    pub leaves: Vec<u8>,
    /// How often a letter whose vote has a given share is right, × 255, per band of the
    /// share (`calibrate::band`), when the forest has been calibrated.
    pub calibration: Option<[u8; calibrate::BANDS]>,
}

#[derive(Debug, Error)]
pub enum ForestError {
    #[error("{0}: not a touchless forest (bad magic)")]
    Magic(String),
    #[error("{0}: forest file version {1}, this build reads versions {OLDEST_VERSION} to {VERSION}")]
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
    /// Readings deeper than this (mm) are not the hand: a probe there reads background. The
    /// engine sets the hand's segmentation cut; images holding only the hand, infinity.
    pub far_mm: f32,
}

/// A pixel's offset scale, `f / d` pixels per millimetre across and down at its depth `d`,
/// in 16.16 fixed point: an offset becomes pixels with one integer multiply, rounded half up.
pub type Scale = (i64, i64);

/// `mm` millimetres in pixels at scale `s`.
#[inline]
fn px(mm: i16, s: i64) -> i32 {
    ((mm as i64 * s + 0x8000) >> 16) as i32
}

impl<'a> Image<'a> {
    /// The image in raw units, as the walks read it.
    #[inline]
    fn raw(&self) -> Raw<'a> {
        let scale = if self.scale_mm > 0.0 { self.scale_mm } else { 1.0 };
        Raw {
            depth: self.depth,
            width: self.width,
            height: self.height,
            scale,
            far: (self.far_mm / scale).clamp(0.0, u16::MAX as f32) as u32,
            background: (BACKGROUND_MM / scale).round() as i32,
        }
    }

    /// Equation 4.1 at pixel (`u`, `v`), with the offsets' scale at the pixel's depth (mm).
    #[inline]
    pub fn response(&self, u: i32, v: i32, s: Scale, offsets: &[i16; 4]) -> f32 {
        self.raw().response(u, v, s, offsets)
    }

    /// Pixel `i`'s coordinates and offset scale, or `None` where it has no reading on the hand.
    #[inline]
    pub fn at(&self, i: usize) -> Option<(i32, i32, Scale)> {
        let d = *self.depth.get(i)? as f32 * self.scale_mm;
        if d <= 0.0 || d > self.far_mm || self.width == 0 {
            return None;
        }
        // At most 2^16 px per mm (a focal length in pixels over a depth of a micrometre).
        let fixed = |f: f32| (f / d * 65_536.0).clamp(-4.3e9, 4.3e9) as i64;
        Some(((i % self.width) as i32, (i / self.width) as i32, (fixed(self.fx), fixed(self.fy))))
    }
}

/// An [`Image`] as the walks read it: raw units, the far cut and the background in them.
struct Raw<'a> {
    depth: &'a [u16],
    width: usize,
    height: usize,
    scale: f32,
    /// Readings above this are not the hand.
    far: u32,
    background: i32,
}

impl Raw<'_> {
    #[inline]
    fn probe(&self, u: i32, v: i32) -> i32 {
        // Negative coordinates wrap to large ones: one comparison per axis.
        if u as u32 as usize >= self.width || v as u32 as usize >= self.height {
            return self.background;
        }
        let r = self.depth.get(v as usize * self.width + u as usize).map_or(0, |&r| r as i32);
        // No reading (0, which wraps) or beyond the far cut: background.
        if (r.wrapping_sub(1) as u32) >= self.far {
            self.background
        } else {
            r
        }
    }

    #[inline]
    fn response(&self, u: i32, v: i32, (sx, sy): Scale, offsets: &[i16; 4]) -> f32 {
        let a = self.probe(u.wrapping_add(px(offsets[0], sx)), v.wrapping_add(px(offsets[1], sy)));
        let b = self.probe(u.wrapping_add(px(offsets[2], sx)), v.wrapping_add(px(offsets[3], sy)));
        (a - b) as f32 * self.scale
    }
}

impl Forest {
    pub fn trees(&self) -> usize {
        self.roots.len()
    }

    pub fn leaves(&self) -> usize {
        self.leaves.len() / LEAF_BYTES
    }

    /// Leaf `l`'s part probabilities (× 255).
    #[inline]
    pub fn leaf_parts(&self, l: usize) -> &[u8] {
        &self.leaves[l * LEAF_BYTES..l * LEAF_BYTES + PARTS]
    }

    /// Leaf `l`'s letter votes (× 255).
    #[inline]
    pub fn leaf_letters(&self, l: usize) -> &[u8] {
        &self.leaves[l * LEAF_BYTES + PARTS..(l + 1) * LEAF_BYTES]
    }

    /// The leaf tree `t` sends pixel (`u`, `v`) to.
    #[inline]
    fn leaf(&self, t: usize, raw: &Raw, u: i32, v: i32, s: Scale) -> usize {
        let mut i = self.roots[t] as usize;
        loop {
            let n = &self.nodes[i];
            if let Some(l) = n.leaf_index() {
                return l;
            }
            i = if raw.response(u, v, s, &n.offsets) < n.threshold { i + 1 } else { n.next as usize };
        }
    }

    /// The leaf tree `t` sends pixel `i` to, or `None` for a pixel without a reading on the
    /// hand.
    pub fn leaf_of(&self, t: usize, img: &Image, i: usize) -> Option<usize> {
        let (u, v, s) = img.at(i)?;
        Some(self.leaf(t, &img.raw(), u, v, s))
    }

    /// Pixel `i`'s part scores summed over the trees (probability × 255 per tree) into `out`;
    /// `false` for a pixel without a reading on the hand.
    pub fn scores(&self, img: &Image, i: usize, out: &mut [u16; PARTS]) -> bool {
        *out = [0; PARTS];
        let Some((u, v, s)) = img.at(i) else { return false };
        let raw = img.raw();
        for t in 0..self.trees() {
            let l = self.leaf(t, &raw, u, v, s);
            for (o, &p) in out.iter_mut().zip(self.leaf_parts(l)) {
                *o += p as u16;
            }
        }
        !self.roots.is_empty()
    }

    /// The part scores of the pixels with a reading on the hand in the square of half-side
    /// `r` round (`u`, `v`), summed over the trees and the pixels into `out`. The fingertip
    /// stage asks this of each candidate tip.
    pub fn patch_scores(&self, img: &Image, u: i32, v: i32, r: i32, out: &mut [u32; PARTS]) {
        *out = [0; PARTS];
        let raw = img.raw();
        for y in v - r..=v + r {
            for x in u - r..=u + r {
                if x < 0 || y < 0 || x as usize >= img.width || y as usize >= img.height {
                    continue;
                }
                let Some((pu, pv, s)) = img.at(y as usize * img.width + x as usize) else { continue };
                for t in 0..self.trees() {
                    let l = self.leaf(t, &raw, pu, pv, s);
                    for (o, &p) in out.iter_mut().zip(self.leaf_parts(l)) {
                        *o += p as u32;
                    }
                }
            }
        }
    }

    /// Pixel `i`'s part (equation 4.5), 0 where it has no reading on the hand.
    #[inline]
    pub fn part(&self, img: &Image, i: usize) -> u8 {
        let mut p = [0; PARTS];
        if self.scores(img, i, &mut p) {
            argmax(&p) as u8
        } else {
            0
        }
    }

    /// Label every pixel; 0 where there is no reading on the hand.
    pub fn label(&self, img: &Image, out: &mut [u8]) {
        for (i, o) in out.iter_mut().enumerate().take(img.depth.len()) {
            *o = self.part(img, i);
        }
    }

    /// Label only `pixels` (indices into the image), writing `out[k]` for `pixels[k]`.
    pub fn label_pixels(&self, img: &Image, pixels: &[u32], out: &mut [u8]) {
        for (o, &i) in out.iter_mut().zip(pixels) {
            *o = self.part(img, i as usize);
        }
    }

    /// [`Forest::label_pixels`], and every pixel's leaves' letter votes added to `votes`.
    pub fn label_and_vote(&self, img: &Image, pixels: &[u32], out: &mut [u8], votes: &mut [u32; LETTERS]) {
        let raw = img.raw();
        for (o, &i) in out.iter_mut().zip(pixels) {
            *o = self.votes_at(img, &raw, i as usize, votes);
        }
    }

    /// Pixel `i`'s part, and its leaves' letter votes added to `votes` (`raw`: the image's
    /// raw view, made once by the caller).
    #[inline]
    fn votes_at(&self, img: &Image, raw: &Raw, i: usize, votes: &mut [u32; LETTERS]) -> u8 {
        let Some((u, v, s)) = img.at(i) else { return 0 };
        // Both tables summed over the trees in 16 bits (at most 255 per tree), the letters
        // then added to `votes` once.
        let mut sum = [0u16; LEAF_BYTES];
        for t in 0..self.trees() {
            let l = self.leaf(t, raw, u, v, s);
            for (o, &x) in sum.iter_mut().zip(&self.leaves[l * LEAF_BYTES..(l + 1) * LEAF_BYTES]) {
                *o = o.saturating_add(x as u16);
            }
        }
        for (o, &x) in votes.iter_mut().zip(&sum[PARTS..]) {
            *o += x as u32;
        }
        argmax(&sum[..PARTS]) as u8
    }

    /// Every hand pixel votes with its leaves' letter histograms (section 4.4.1): the letter
    /// with the most votes and its share of all the votes, or `None` for a hand without
    /// depth or whose leaves hold no letter.
    pub fn letter(&self, img: &Image) -> Option<(usize, f32)> {
        let mut votes = [0u32; LETTERS];
        let raw = img.raw();
        for i in 0..img.depth.len() {
            self.votes_at(img, &raw, i, &mut votes);
        }
        winner(&votes)
    }

    /// The letter's confidence for a vote with `share`: how often such a letter was right
    /// on the calibration scenes, or the share itself for a forest not calibrated.
    pub fn letter_confidence(&self, share: f32) -> f32 {
        match &self.calibration {
            Some(c) => f32::from(c[calibrate::band(share)]) / 255.0,
            None => share,
        }
    }

    /// The file's bytes: magic, version, counts, then the nodes and the leaf tables, all
    /// little-endian, then the calibration (a flag byte, and its bands when set), then an
    /// FNV-1a checksum of everything before it.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(40 + self.roots.len() * 4 + self.nodes.len() * NODE_BYTES + self.leaves.len());
        b.extend_from_slice(MAGIC);
        for x in [VERSION, PARTS as u32, LETTERS as u32, self.roots.len() as u32, self.nodes.len() as u32, self.leaves() as u32] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for r in &self.roots {
            b.extend_from_slice(&r.to_le_bytes());
        }
        for n in &self.nodes {
            for o in n.offsets {
                b.extend_from_slice(&o.to_le_bytes());
            }
            b.extend_from_slice(&n.threshold.to_le_bytes());
            b.extend_from_slice(&n.next.to_le_bytes());
        }
        // The file keeps the part tables of every leaf, then their letter tables.
        for l in 0..self.leaves() {
            b.extend_from_slice(self.leaf_parts(l));
        }
        for l in 0..self.leaves() {
            b.extend_from_slice(self.leaf_letters(l));
        }
        // The calibration: a flag, then its bands when set.
        match &self.calibration {
            Some(c) => {
                b.push(1);
                b.extend_from_slice(c);
            }
            None => b.push(0),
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
        if !(OLDEST_VERSION..=VERSION).contains(&version) {
            return Err(ForestError::Version(n, version));
        }
        let (parts, letters, trees, nodes, leaves) = (r.u32()?, r.u32()?, r.u32()? as usize, r.u32()? as usize, r.u32()? as usize);
        if parts as usize != PARTS || letters as usize != LETTERS {
            return Err(ForestError::Invalid(n, format!("{parts} parts and {letters} letters, not {PARTS} and {LETTERS}")));
        }
        let body = (trees as u64) * 4 + (nodes as u64) * NODE_BYTES as u64 + (leaves as u64) * (PARTS + LETTERS) as u64;
        // Version 3's calibration block: its flag, and the bands when the flag is set.
        let calibrated = version >= 3 && b.len() as u64 > r.at as u64 + body + 8 && b[(r.at as u64 + body) as usize] == 1;
        let cal = if version < 3 {
            0
        } else if calibrated {
            1 + calibrate::BANDS as u64
        } else {
            1
        };
        if b.len() as u64 != r.at as u64 + body + cal + 8 {
            return Err(ForestError::Truncated(n, b.len()));
        }
        let stored = u64::from_le_bytes(b[b.len() - 8..].try_into().map_err(|_| ForestError::Truncated(n.clone(), b.len()))?);
        if fnv1a(&b[..b.len() - 8]) != stored {
            return Err(ForestError::Checksum(n));
        }
        let roots = (0..trees).map(|_| r.u32()).collect::<Result<Vec<_>, _>>()?;
        let mut ns = Vec::with_capacity(nodes);
        for _ in 0..nodes {
            let offsets = [r.i16()?, r.i16()?, r.i16()?, r.i16()?];
            ns.push(Node { offsets, threshold: r.f32()?, next: r.u32()? });
        }
        let parts = r.bytes(leaves * PARTS)?.to_vec();
        let letters = r.bytes(leaves * LETTERS)?;
        let mut tables = Vec::with_capacity(leaves * LEAF_BYTES);
        for (p, l) in parts.chunks_exact(PARTS).zip(letters.chunks_exact(LETTERS)) {
            tables.extend_from_slice(p);
            tables.extend_from_slice(l);
        }
        let calibration = if calibrated {
            r.bytes(1)?;
            Some(r.bytes(calibrate::BANDS)?.try_into().map_err(|_| ForestError::Truncated(n.clone(), b.len()))?)
        } else {
            None
        };
        let f = Forest { roots, nodes: ns, leaves: tables, calibration };
        f.check().map_err(|e| ForestError::Invalid(n, e))?;
        Ok(f)
    }

    pub fn load(path: &std::path::Path) -> Result<Forest, ForestError> {
        let name = path.display().to_string();
        let b = std::fs::read(path).map_err(|e| ForestError::Io(name.clone(), e))?;
        Forest::from_bytes(&name, &b)
    }

    /// Every tree reaches only leaves: indices in range, children after their parents (so no
    /// walk can loop), thresholds finite.
    fn check(&self) -> Result<(), String> {
        let leaves = self.leaves();
        for &r in &self.roots {
            if r as usize >= self.nodes.len() {
                return Err(format!("a root at node {r} of {}", self.nodes.len()));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            match n.leaf_index() {
                Some(l) if l >= leaves => return Err(format!("node {i} names leaf {l} of {leaves}")),
                Some(_) => {}
                None => {
                    if !n.threshold.is_finite() {
                        return Err(format!("node {i} has a threshold that is not finite"));
                    }
                    if i + 1 >= self.nodes.len() || n.next as usize <= i + 1 || n.next as usize >= self.nodes.len() {
                        return Err(format!("node {i} has children out of order"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The letter with the most votes and its share of them; `None` without votes.
pub fn winner(votes: &[u32; LETTERS]) -> Option<(usize, f32)> {
    let total: u64 = votes.iter().map(|&v| v as u64).sum();
    (total > 0).then(|| {
        let best = argmax(votes);
        (best, (votes[best] as f64 / total as f64) as f32)
    })
}

fn argmax<T: PartialOrd + Copy>(p: &[T]) -> usize {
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
    fn i16(&mut self) -> Result<i16, ForestError> {
        let s = self.bytes(2)?;
        Ok(i16::from_le_bytes([s[0], s[1]]))
    }
    fn bytes(&mut self, n: usize) -> Result<&[u8], ForestError> {
        let s = self.b.get(self.at..self.at + n).ok_or_else(|| ForestError::Truncated(self.name.to_string(), self.b.len()))?;
        self.at += n;
        Ok(s)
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

    /// The model that ships parses, and labels scenes of the families held out of its
    /// training far better than chance: its mean recall over the parts is over three times
    /// chance's 1 in 17. (Plain pixel accuracy is no test here: the forearm alone covers
    /// about 60% of these scenes' hand pixels.)
    #[test]
    fn the_shipped_forest_beats_chance_on_families_it_never_saw() {
        let forest = stage::shipped().expect("the shipped forest parses");
        assert_eq!(forest.trees(), 3);
        let test = data::render(&["arm-top", "second-person", "clutter", "children"], 24, 77).expect("render");
        let (acc, confusion) = evaluate(&forest, &test);
        let totals: Vec<u64> = confusion.iter().map(|r| r.iter().sum()).collect();
        let recalls: Vec<f64> = (1..PARTS).filter(|&c| totals[c] > 0).map(|c| confusion[c][c] as f64 / totals[c] as f64).collect();
        let balanced = recalls.iter().sum::<f64>() / recalls.len().max(1) as f64;
        eprintln!("shipped forest: pixel accuracy {acc:.3}, mean part recall {balanced:.3} over {} parts", recalls.len());
        assert!(recalls.len() >= 15, "the scenes show most parts ({})", recalls.len());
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

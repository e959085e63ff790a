//! The engine's hand-part stage: the forest labels each observed hand's pixels with parts
//! ([`HandEstimate::parts`]) and the same pass's leaves vote the hand's letter
//! ([`HandEstimate::letter`], section 4.4.1).
//!
//! A hand's pixels are its blob's segmentation lattice points; where one blob holds several
//! hands (touching hands, or one arm split in two), each point goes to the nearest palm. At
//! most [`ForestConfig::max_pixels`] points per hand are read, spread evenly over the blob,
//! so the stage's cost is bounded whatever the hand's size. Probes read the frame itself,
//! with everything deeper than the blob's cut as background, as the forest was trained.
//!
//! [`HandEstimate::parts`]: crate::estimate::HandEstimate::parts
//! [`HandEstimate::letter`]: crate::estimate::HandEstimate::letter

use std::sync::{Arc, OnceLock};

use serde::{Deserialize, Serialize};

use super::{winner, Forest, Image, LETTERS};
use crate::config::ConfigError;
use crate::depth::{DepthFrame, Intrinsics};
use crate::estimate::{Letter, PartPixel, MAX_OBSERVATIONS};
use crate::fingertips::HandObservation;
use crate::segment::Segmentation;

/// The configuration file's `[forest]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForestConfig {
    /// Run the forest on every hand (part labels and a letter per hand).
    pub enabled: bool,
    /// At most this many of a hand's pixels are labelled per frame.
    pub max_pixels: u32,
}

impl Default for ForestConfig {
    fn default() -> Self {
        ForestConfig { enabled: true, max_pixels: 200 }
    }
}

impl ForestConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=65_536).contains(&self.max_pixels) {
            return Err(ConfigError::invalid("forest.max_pixels", self.max_pixels, "must be between 1 and 65536"));
        }
        Ok(())
    }
}

/// The model that ships with touchless (`scripts/train-shipped-forest.sh` rebuilds it).
const SHIPPED: &[u8] = include_bytes!("shipped.tlf");

/// The shipped forest, parsed once. The file is checked like any other; a build whose
/// shipped model does not parse runs without the stage (and says so).
pub fn shipped() -> Option<Arc<Forest>> {
    static FOREST: OnceLock<Option<Arc<Forest>>> = OnceLock::new();
    FOREST
        .get_or_init(|| match Forest::from_bytes("shipped forest", SHIPPED) {
            Ok(f) => Some(Arc::new(f)),
            Err(e) => {
                tracing::error!("{e}; running without hand parts");
                None
            }
        })
        .clone()
}

/// The stage: a forest (or none) and its settings.
pub struct PartStage {
    pub config: ForestConfig,
    forest: Option<Arc<Forest>>,
    scratch: Scratch,
}

/// One hand's sampled pixels and their labels (room for `PartStage::capacity`).
struct Scratch {
    pixels: Vec<u32>,
    labels: Vec<u8>,
}

impl PartStage {
    /// The stage with the shipped forest, when enabled.
    pub fn new(config: ForestConfig) -> Self {
        let cap = Self::capacity(&config);
        let forest = if config.enabled { shipped() } else { None };
        PartStage { config, forest, scratch: Scratch { pixels: Vec::with_capacity(cap), labels: vec![0; cap] } }
    }

    /// Labelled pixels a hand can hold (`HandEstimate::parts`' room, reserved up front).
    pub fn capacity(config: &ForestConfig) -> usize {
        config.max_pixels as usize + 1
    }

    /// Use `forest` instead of the shipped one.
    pub fn set_forest(&mut self, forest: Arc<Forest>) {
        self.forest = self.config.enabled.then_some(forest);
    }

    /// The stage's forest, shared (the fingertip stage reads its labels too).
    pub fn shared(&self) -> Option<Arc<Forest>> {
        self.forest.clone()
    }

    pub fn forest(&self) -> Option<&Forest> {
        self.forest.as_deref()
    }

    /// Label and vote every observation; `blob_of[k]` is the blob observation `k` came from.
    pub fn run(&mut self, seg: &Segmentation, frame: &DepthFrame, k: &Intrinsics, obs: &mut [HandObservation], blob_of: &[u16]) {
        let Some(forest) = self.forest.as_deref() else { return };
        let img = Image {
            depth: &frame.raw,
            width: frame.width as usize,
            height: frame.height as usize,
            scale_mm: frame.scale_mm,
            fx: k.fx as f32,
            fy: k.fy as f32,
            far_mm: f32::INFINITY,
        };
        let mut palms = [[0.0f32; 2]; MAX_OBSERVATIONS];
        for (p, o) in palms.iter_mut().zip(obs.iter()) {
            *p = o.hand.palm_px;
        }
        let n = obs.len().min(palms.len()).min(blob_of.len());
        for i in 0..n {
            let Some(blob) = seg.blobs.get(blob_of[i] as usize) else { continue };
            let pixels = seg.pixels.get(blob.range.0 as usize..blob.range.1 as usize).unwrap_or(&[]);
            let img = Image { far_mm: blob.cut_mm, ..img };
            let owner = Owner { me: i, palms: &palms[..n], blob_of: &blob_of[..n], width: frame.width.max(1) };
            self.scratch.label(&self.config, forest, &img, pixels, &owner, &mut obs[i]);
        }
    }
}

impl Scratch {
    /// One hand: its share of the blob's points, labelled, and its letter.
    fn label(&mut self, config: &ForestConfig, forest: &Forest, img: &Image, pixels: &[u32], owner: &Owner, o: &mut HandObservation) {
        let shared = owner.blob_of.iter().filter(|&&b| b == owner.blob_of[owner.me]).count();
        let cap = PartStage::capacity(config);
        let stride = pixels.len().div_ceil(config.max_pixels as usize * shared).max(1);
        self.pixels.clear();
        for &p in pixels.iter().step_by(stride) {
            if self.pixels.len() < cap && (shared == 1 || owner.owns(p)) {
                self.pixels.push(p);
            }
        }
        let labels = &mut self.labels[..self.pixels.len()];
        let mut votes = [0u32; LETTERS];
        forest.label_and_vote(img, &self.pixels, labels, &mut votes);
        let parts = &mut o.hand.parts;
        parts.clear();
        parts.reserve(cap);
        for (&pixel, &part) in self.pixels.iter().zip(labels.iter()) {
            if part != 0 {
                parts.push(PartPixel { pixel, part });
            }
        }
        o.hand.letter =
            winner(&votes).map(|(l, share)| Letter { letter: crate::hand::LETTERS[l], confidence: forest.letter_confidence(share) });
    }
}

/// Which of a blob's hands a pixel belongs to: the one with the nearest palm.
struct Owner<'a> {
    me: usize,
    palms: &'a [[f32; 2]],
    blob_of: &'a [u16],
    width: u32,
}

impl Owner<'_> {
    fn owns(&self, pixel: u32) -> bool {
        let (u, v) = ((pixel % self.width) as f32, (pixel / self.width) as f32);
        let d = |p: &[f32; 2]| (p[0] - u).powi(2) + (p[1] - v).powi(2);
        let mine = d(&self.palms[self.me]);
        let b = self.blob_of[self.me];
        !self.palms.iter().zip(self.blob_of).enumerate().any(|(j, (p, &bj))| j != self.me && bj == b && d(p) < mine)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Engine, EngineConfig};
    use crate::forest::PARTS;
    use crate::synth::sensor::SensorKind;
    use crate::track::TrackedFrame;

    /// With the shipped forest every hand the engine finds gets labelled pixels of its own
    /// blob and a letter vote, and its track reports the letter; with `[forest]` off, none.
    #[test]
    fn every_hand_gets_parts_and_a_letter_and_none_when_the_stage_is_off() {
        let (frames, k) = crate::synth::sample_frames("counting", SensorKind::Tof, 9, 20).expect("built-in script");
        let mut e = Engine::new(EngineConfig::default());
        let mut out = TrackedFrame::default();
        let cap = PartStage::capacity(&ForestConfig::default());
        let mut labelled = 0;
        for (i, f) in frames.iter().enumerate() {
            e.process(f, &k, i as f64 * 33.3, &mut out);
            for h in e.estimates() {
                assert!(h.parts.len() <= cap, "{} pixels", h.parts.len());
                for p in &h.parts {
                    assert!((1..PARTS as u8).contains(&p.part), "part {}", p.part);
                    assert_ne!(f.raw.get(p.pixel as usize).copied().unwrap_or(0), 0, "pixel {} has depth", p.pixel);
                }
                if !h.parts.is_empty() {
                    labelled += 1;
                    let l = h.letter.expect("a hand with labelled pixels votes a letter");
                    assert!(l.confidence > 0.0 && l.confidence <= 1.0 && crate::hand::LETTERS.contains(&l.letter), "{l:?}");
                }
            }
            assert!(out.hands().iter().all(|h| h.letter.is_some()), "tracks carry the letter");
        }
        assert!(labelled >= 15, "{labelled} of 20 frames had a labelled hand");

        let off = EngineConfig { forest: ForestConfig { enabled: false, ..Default::default() }, ..Default::default() };
        let mut e = Engine::new(off);
        let mut hands = 0;
        for (i, f) in frames.iter().enumerate() {
            e.process(f, &k, i as f64 * 33.3, &mut out);
            hands += e.estimates().count();
            assert!(e.estimates().all(|h| h.parts.is_empty() && h.letter.is_none()));
        }
        assert!(hands >= 15 && e.forest().is_none());
    }

    #[test]
    fn a_shared_blob_gives_each_pixel_to_the_nearest_palm() {
        let (palms, blobs) = ([[10.0, 10.0], [30.0, 10.0], [11.0, 10.0]], [0u16, 0, 1]);
        let owner = |me| Owner { me, palms: &palms, blob_of: &blobs, width: 100 };
        // Pixel (12, 10): nearest the third palm, but that hand lies in another blob.
        assert!(owner(0).owns(10 * 100 + 12));
        assert!(!owner(1).owns(10 * 100 + 12));
        assert!(owner(1).owns(10 * 100 + 25));
    }

    #[test]
    fn a_bad_pixel_budget_is_named() {
        let e = EngineConfig::from_toml("[forest]\nmax_pixels = 0\n").expect_err("zero");
        assert!(e.to_string().starts_with("forest.max_pixels = 0"), "{e}");
    }
}

//! `touchless segment SEQ --forest FILE --out DIR`: label every hand pixel of a sequence
//! with the forest's parts and write one 8-bit label PNG per frame, in the spec's values.
//! The hand's pixels are the sequence's own labelled ones when it has labels (and then the
//! pixel accuracy against them is reported), else those the segmenter finds in front of its
//! cut inside each hand's box.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use touchless::depth::{self, png_io, DepthFrame};
use touchless::forest::{Forest, Image, PARTS};
use touchless::segment::{Segmentation, Segmenter};

#[derive(Debug, Args)]
pub struct SegmentArgs {
    /// The sequence (any supported format).
    pub seq: String,
    /// The forest (`touchless train forest`).
    #[arg(long)]
    pub forest: PathBuf,
    /// Output folder for the label PNGs (created).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: SegmentArgs) -> anyhow::Result<()> {
    let forest = Forest::load(&a.forest)?;
    let mut r = depth::open(&a.seq).with_context(|| format!("cannot open {}", a.seq))?;
    let meta = r.meta().clone();
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut frame = DepthFrame::new(meta.width, meta.height, meta.depth_scale_mm as f32);
    let (mut truth, mut hand, mut out) = (Vec::new(), Vec::new(), Vec::new());
    let mut segmenter = Segmenter::new(Default::default());
    let mut seg = Segmentation::default();
    let (mut right, mut all) = (0u64, 0u64);
    let mut confusion = vec![[0u64; PARTS]; PARTS];
    for i in 0..r.len() {
        r.read_frame(i, &mut frame)?;
        let labelled = r.read_labels(i, &mut truth)?;
        hand.clear();
        if labelled {
            hand.extend(frame.raw.iter().zip(&truth).map(|(&z, &l)| if (1..PARTS as u8).contains(&l) { z } else { 0 }));
        } else {
            segmenter.run(&frame, &meta.intrinsics, &mut seg);
            hand.resize(frame.raw.len(), 0);
            mask_blobs(&frame, &seg, &mut hand);
        }
        let img = Image {
            depth: &hand,
            width: meta.width as usize,
            height: meta.height as usize,
            scale_mm: meta.depth_scale_mm as f32,
            fx: meta.intrinsics.fx as f32,
            fy: meta.intrinsics.fy as f32,
            far_mm: f32::INFINITY,
        };
        out.clear();
        out.resize(hand.len(), 0);
        forest.label(&img, &mut out);
        if labelled {
            for (&t, &p) in truth.iter().zip(&out) {
                if (1..PARTS as u8).contains(&t) {
                    confusion[t as usize][p as usize] += 1;
                    all += 1;
                    right += (t == p) as u64;
                }
            }
        }
        png_io::write_gray8(&a.out.join(format!("{i:06}.png")), meta.width, meta.height, &out)?;
    }
    outln!("labelled {} frames into {}", r.len(), a.out.display());
    if all > 0 {
        outln!("pixel accuracy against the sequence's labels: {:.1}% of {all} hand pixels", 100.0 * right as f64 / all as f64);
        let per: Vec<String> = (1..PARTS)
            .map(|c| {
                let n: u64 = confusion[c].iter().sum();
                format!("{c}:{:.0}", 100.0 * confusion[c][c] as f64 / n.max(1) as f64)
            })
            .collect();
        outln!("per part (%): {}", per.join(" "));
    }
    Ok(())
}

/// The segmenter's hands at full resolution: each blob's box, the readings in front of its
/// cut and no nearer than its nearest lattice reading less 20 mm.
fn mask_blobs(frame: &DepthFrame, seg: &Segmentation, out: &mut [u16]) {
    out.fill(0);
    let w = frame.width as usize;
    let scale = frame.scale_mm;
    for b in &seg.blobs {
        let (u0, u1, v0, v1) = b.bbox;
        for v in v0 as usize..(v1 as usize).min(frame.height as usize) {
            for u in u0 as usize..(u1 as usize).min(w) {
                let z = frame.raw[v * w + u];
                let mm = z as f32 * scale;
                if z != 0 && mm <= b.cut_mm && mm >= b.z_min_mm - 20.0 {
                    out[v * w + u] = z;
                }
            }
        }
    }
}

//! The forest's letter vote on a sequence with a letter per frame (the real Surrey ASL
//! crops): `cargo run --release --example forest_letters -- FOREST SEQ`. The hand is the
//! readings within 150 mm of the frame's nearest (2nd percentile) depth.
use touchless::depth::{self, DepthFrame};
use touchless::forest::{Forest, Image};
use touchless::hand::LETTERS;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    anyhow::ensure!(a.len() == 3, "usage: forest_letters FOREST SEQ");
    let forest = Forest::load(std::path::Path::new(&a[1]))?;
    let mut r = depth::open(&a[2])?;
    let m = r.meta().clone();
    let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
    let (mut right, mut n) = (0, 0);
    let mut hand = Vec::new();
    for i in 0..r.len() {
        r.read_frame(i, &mut f)?;
        let Some(truth) = r.truth(i).and_then(|t| t.hands.first()).and_then(|h| h.letter.clone()) else { continue };
        let mut zs: Vec<u16> = f.raw.iter().copied().filter(|&z| z > 0).collect();
        zs.sort();
        let near = zs.get(zs.len() / 50).copied().unwrap_or(0) as f32 * f.scale_mm;
        hand.clear();
        hand.extend(f.raw.iter().map(|&z| if z > 0 && (z as f32 * f.scale_mm) <= near + 150.0 { z } else { 0 }));
        let img = Image {
            depth: &hand,
            width: m.width as usize,
            height: m.height as usize,
            scale_mm: f.scale_mm,
            fx: m.intrinsics.fx as f32,
            fy: m.intrinsics.fy as f32,
            far_mm: f32::INFINITY,
        };
        let got = forest.letter(&img).map(|(k, _)| LETTERS[k].to_string());
        n += 1;
        if got.as_deref() == Some(truth.as_str()) {
            right += 1;
        }
    }
    println!("letters: {right} of {n} ({:.1}%)", 100.0 * right as f64 / n.max(1) as f64);
    Ok(())
}

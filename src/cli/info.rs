//! `touchless info`: validate a sequence and summarise it.

use anyhow::Context;
use clap::Args;

use touchless::depth::{self, seq::validate_all};

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A sequence: a touchless-seq/1 folder, an ICVL labels file or folder, an MSRA 2015
    /// gesture folder or an NYU folder (prefix with seq:, icvl:, msra: or nyu: to force).
    pub seq: String,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: InfoArgs) -> anyhow::Result<()> {
    let mut reader = depth::open(&a.seq).context("cannot open the sequence")?;
    let summary = validate_all(reader.as_mut()).with_context(|| format!("{} is not a valid sequence", a.seq))?;
    let m = reader.meta().clone();
    let (mut hands, mut joints, mut letters, mut tips) = (0usize, false, 0usize, 0usize);
    for i in 0..reader.len() {
        if let Some(t) = reader.truth(i) {
            hands = hands.max(t.hands.len());
            for h in &t.hands {
                joints |= h.joints.as_ref().is_some_and(|j| j.iter().any(|p| p.is_some()));
                letters += h.letter.is_some() as usize;
                tips += h.scored_tips().count();
            }
        }
    }
    let gestures = reader.gestures().map(|g| g.len());
    if a.json {
        let v = serde_json::json!({
            "path": a.seq, "format": reader.format_name(), "frames": m.frames, "width": m.width, "height": m.height,
            "intrinsics": m.intrinsics, "depth_scale_mm": m.depth_scale_mm, "fps": m.fps, "sensor": m.sensor,
            "duration_ms": summary.duration_ms, "depth_range_mm": summary.depth_range_mm, "valid_fraction": summary.mean_valid_fraction,
            "truth": reader.has_truth(), "max_hands": hands, "joints": joints, "scored_tips": tips, "letter_frames": letters,
            "labels": summary.frames_with_labels, "gestures": gestures,
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let k = m.intrinsics;
    outln!("{}: {} sequence, valid", a.seq, reader.format_name());
    outln!("  frames      {} at {} fps ({:.2} s)", m.frames, m.fps, summary.duration_ms / 1000.0);
    outln!("  size        {}x{}", m.width, m.height);
    outln!("  intrinsics  fx {} fy {} cx {} cy {}", k.fx, k.fy, k.cx, k.cy);
    outln!("  depth unit  {} mm", m.depth_scale_mm);
    match summary.depth_range_mm {
        Some((lo, hi)) => outln!("  depth range {lo:.0}-{hi:.0} mm, {:.1}% of pixels valid", 100.0 * summary.mean_valid_fraction),
        None => outln!("  depth range none (every pixel is 0)"),
    }
    outln!("  sensor      {}", if m.sensor.is_empty() { "(not given)" } else { &m.sensor });
    let mut truth = Vec::new();
    if reader.has_truth() {
        truth.push(format!("truth for every frame (up to {hands} hands)"));
        if joints {
            truth.push("joints".into());
        }
        if tips > 0 {
            truth.push(format!("{tips} scored fingertips"));
        }
        if letters > 0 {
            truth.push(format!("letters in {letters} hand-frames"));
        }
    }
    if summary.frames_with_labels > 0 {
        truth.push(format!("part labels for {} frames", summary.frames_with_labels));
    }
    if let Some(g) = gestures {
        truth.push(format!("{g} labelled gestures"));
    }
    outln!("  truth       {}", if truth.is_empty() { "none".to_string() } else { truth.join(", ") });
    Ok(())
}

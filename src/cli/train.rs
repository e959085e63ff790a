//! `touchless train forest`: train the hand-part forest on rendered scene families and report
//! its pixel accuracy on families it never saw. `touchless train calibrate`: map a forest's
//! letter vote shares to how often its letters are right, through the whole engine.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};

use touchless::forest::data::{self, HELD_OUT};
use touchless::forest::train::{evaluate, evaluate_letters, train, TrainConfig};
use touchless::forest::PARTS;
use touchless::synth::family::FAMILIES;

#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(subcommand)]
    pub what: TrainWhat,
}

#[derive(Debug, Subcommand)]
pub enum TrainWhat {
    /// The hand-part forest (thesis chapter 4).
    Forest(ForestArgs),
    /// A calibrated letter confidence for a forest, written into a copy of it.
    Calibrate(CalibrateArgs),
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The forest to calibrate [default: the shipped one].
    #[arg(long)]
    pub forest: Option<PathBuf>,
    /// Where to write the calibrated forest.
    #[arg(long)]
    pub out: PathBuf,
    /// Scenes of the letters family per sensor; the families trained on (hands showing no
    /// letter) get a quarter as many each, at least one.
    #[arg(long, default_value_t = 8)]
    pub scenes: u64,
    /// Frames tracked per scene.
    #[arg(long, default_value_t = 150)]
    pub frames: usize,
    /// Seed of the first scene (the scenes use this seed and those after it).
    #[arg(long, default_value_t = 1000)]
    pub seed: u64,
}

fn calibrate(a: CalibrateArgs) -> anyhow::Result<()> {
    use rayon::prelude::*;
    use touchless::forest::calibrate::{measure, Tally, BANDS};
    use touchless::synth::sensor::SensorKind;
    let forest = match &a.forest {
        Some(p) => touchless::forest::Forest::load(p)?,
        None => (*touchless::forest::stage::shipped().context("this build ships no forest")?).clone(),
    };
    let mut scenes = Vec::new();
    for kind in [SensorKind::Tof, SensorKind::Kinect] {
        for s in 0..a.scenes {
            scenes.push(("letters", kind, a.seed + s));
        }
        for (i, f) in FAMILIES.iter().map(|f| f.0).filter(|f| *f != "letters" && !HELD_OUT.contains(f)).enumerate() {
            for s in 0..(a.scenes / 4).max(1) {
                scenes.push((f, kind, a.seed + 100 * (i as u64 + 1) + s));
            }
        }
    }
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(scenes.len() as u64);
    let tallies: Vec<Tally> = scenes
        .par_iter()
        .map(|s| {
            let t = measure(&forest, &[*s], a.frames);
            bar.inc(1);
            t
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    let mut tally = Tally::default();
    for t in &tallies {
        for b in 0..BANDS {
            tally.seen[b] += t.seen[b];
            tally.right[b] += t.right[b];
        }
    }
    let table = tally.table();
    let calibrated = touchless::forest::Forest { calibration: Some(table), ..forest };
    std::fs::write(&a.out, calibrated.to_bytes()).with_context(|| format!("{}: cannot write the forest", a.out.display()))?;
    let letters: u64 = tally.seen.iter().sum();
    outln!(
        "calibrated on {} scenes ({} letters) in {:.1} s; wrote {}",
        scenes.len(),
        letters,
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    for b in (0..BANDS).filter(|&b| tally.seen[b] > 0) {
        outln!(
            "share {:.3}-{:.3}: {} letters, {:.1}% right, confidence {:.2}",
            b as f64 / 64.0,
            (b + 1) as f64 / 64.0,
            tally.seen[b],
            100.0 * tally.right[b] as f64 / tally.seen[b] as f64,
            table[b] as f64 / 255.0
        );
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct ForestArgs {
    /// Training frames, one per rendered scene.
    #[arg(long, default_value_t = 2000)]
    pub frames: usize,
    /// Seed of the scenes and of the training's random draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write the forest.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 3)]
    pub trees: usize,
    #[arg(long, default_value_t = 20)]
    pub depth: usize,
    /// Random offset pairs tried per node.
    #[arg(long, default_value_t = 400)]
    pub candidates: usize,
    /// Pixels drawn per training frame (class-balanced).
    #[arg(long, default_value_t = 600)]
    pub pixels: usize,
    /// Families to train on (comma-separated); by default every family but those only ever
    /// measured (docs/scene-families.md).
    #[arg(long, value_delimiter = ',')]
    pub families: Vec<String>,
    /// Frames rendered per group to measure on (held-out families; trained families with
    /// other seeds).
    #[arg(long, default_value_t = 200)]
    pub test_frames: usize,
    /// Turn each training frame that shows no letter by a random angle within ±ROLL degrees
    /// about the optical axis, so that hands at any turn in the image are learnt (0: as
    /// rendered). Test frames are never turned.
    #[arg(long, default_value_t = 180.0)]
    pub roll: f32,
}

pub fn run(a: TrainArgs) -> anyhow::Result<()> {
    let a = match a.what {
        TrainWhat::Forest(a) => a,
        TrainWhat::Calibrate(c) => return calibrate(c),
    };
    let names: Vec<&str> = FAMILIES.iter().map(|f| f.0).collect();
    let train_fams: Vec<&str> = if a.families.is_empty() {
        names.iter().copied().filter(|n| !HELD_OUT.contains(n)).collect()
    } else {
        for f in &a.families {
            anyhow::ensure!(names.contains(&f.as_str()), "{f}: not a scene family (see touchless synth --list)");
        }
        a.families.iter().map(String::as_str).collect()
    };
    let held: Vec<&str> = names.iter().copied().filter(|n| !train_fams.contains(n)).collect();
    let cfg = TrainConfig {
        trees: a.trees,
        max_depth: a.depth,
        candidates: a.candidates,
        pixels_per_frame: a.pixels,
        seed: a.seed,
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let frames = data::render_rolled(&train_fams, a.frames, a.seed, a.roll).map_err(anyhow::Error::msg)?;
    let rendered = started.elapsed().as_secs_f64();
    let bar = indicatif::ProgressBar::new(cfg.trees as u64);
    bar.set_message(format!("training {} trees on {} frames", cfg.trees, frames.len()));
    let forest = train(&frames, &cfg, &|t| bar.set_position(t as u64));
    bar.finish_and_clear();
    let trained = started.elapsed().as_secs_f64() - rendered;
    let bytes = forest.to_bytes();
    std::fs::write(&a.out, &bytes).with_context(|| format!("{}: cannot write the forest", a.out.display()))?;
    outln!(
        "trained {} trees ({} nodes) on {} frames of {} in {trained:.1} s (rendering {rendered:.1} s); wrote {} ({:.1} MB)",
        forest.trees(),
        forest.nodes.len(),
        frames.len(),
        train_fams.join(", "),
        a.out.display(),
        bytes.len() as f64 / 1e6
    );
    for (what, fams, seed) in
        [("trained families, new scenes", train_fams.clone(), a.seed ^ 0x7e57), ("held-out families", held, a.seed ^ 0x4e1d)]
    {
        if fams.is_empty() || a.test_frames == 0 {
            continue;
        }
        let test = data::render(&fams, a.test_frames, seed).map_err(anyhow::Error::msg)?;
        let (acc, confusion) = evaluate(&forest, &test);
        let per: Vec<String> = (1..PARTS)
            .map(|c| {
                let n: u64 = confusion[c].iter().sum();
                format!("{c}:{:.0}", 100.0 * confusion[c][c] as f64 / n.max(1) as f64)
            })
            .collect();
        outln!(
            "pixel accuracy, {what} ({}): {:.1}% over {} frames; per part % {}",
            fams.join(", "),
            100.0 * acc,
            test.len(),
            per.join(" ")
        );
        let (letters, n, _) = evaluate_letters(&forest, &test);
        if n > 0 {
            outln!("letters, {what}: {:.1}% of {n} frames showing a letter", 100.0 * letters);
        }
    }
    Ok(())
}

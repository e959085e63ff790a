//! `touchless train forest`: train the hand-part forest on rendered scene families and report
//! its pixel accuracy on families it never saw.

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
    /// Families to train on (comma-separated); by default every family but the held-out ones
    /// (arm-top, second-person, clutter, children).
    #[arg(long, value_delimiter = ',')]
    pub families: Vec<String>,
    /// Frames rendered per group to measure on (held-out families; trained families with
    /// other seeds).
    #[arg(long, default_value_t = 200)]
    pub test_frames: usize,
}

pub fn run(a: TrainArgs) -> anyhow::Result<()> {
    let TrainWhat::Forest(a) = a.what;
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
    let frames = data::render(&train_fams, a.frames, a.seed).map_err(anyhow::Error::msg)?;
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

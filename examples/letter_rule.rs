//! Which rule turns a hand's leaves into its letter: `cargo run --release --example
//! letter_rule -- FOREST [FRAMES] [SEED]` renders letter-family frames and scores the sum of
//! the leaves' letter votes (the stage's rule) against the sum of their logarithms (naive
//! Bayes over the pixels, each leaf's votes normalised over the letters).
use touchless::forest::{data, Forest, LETTERS};

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let forest = Forest::load(std::path::Path::new(a.get(1).map(String::as_str).unwrap_or("src/forest/shipped.tlf")))?;
    let n: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let seed: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(4242);
    let frames = data::render(&["letters"], n, seed).map_err(anyhow::Error::msg)?;
    let (mut sum_right, mut log_right, mut shown) = (0, 0, 0);
    for f in &frames {
        let Some(truth) = f.letter else { continue };
        shown += 1;
        let img = f.image();
        let (mut sum, mut log) = ([0f64; LETTERS], [0f64; LETTERS]);
        for i in 0..f.depth.len() {
            for t in 0..forest.trees() {
                let Some(l) = forest.leaf_of(t, &img, i) else { break };
                let votes = forest.leaf_letters(l);
                let total: f64 = votes.iter().map(|&v| v as f64).sum::<f64>() + LETTERS as f64 * 0.5;
                for k in 0..LETTERS {
                    sum[k] += votes[k] as f64;
                    log[k] += ((votes[k] as f64 + 0.5) / total).ln();
                }
            }
        }
        let best = |x: &[f64; LETTERS]| (0..LETTERS).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap_or(0);
        sum_right += (best(&sum) == truth as usize) as usize;
        log_right += (best(&log) == truth as usize) as usize;
    }
    let pct = |r: usize| 100.0 * r as f64 / shown.max(1) as f64;
    println!("{shown} letter frames: sum of votes {:.1}%, sum of logs {:.1}%", pct(sum_right), pct(log_right));
    Ok(())
}

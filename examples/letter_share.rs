//! The letter vote's share against how often it is right: each tracked hand with a letter
//! is paired with the nearest true hand (palm within 80 mm); the letter is right when that
//! hand shows it (a hand showing no letter makes every letter wrong). Prints, per band of
//! the vote share, the hands and the share right: what a calibrated confidence would map.
//! `cargo run --release --example letter_share -- SEQ...`
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;

fn main() -> anyhow::Result<()> {
    const BANDS: usize = 12;
    let mut bands = [(0usize, 0usize); BANDS];
    for path in std::env::args().skip(1) {
        let mut r = depth::open(&path)?;
        let m = r.meta().clone();
        let mut p = Pipeline::new(EngineConfig::default().for_sensor(m.min_range_mm()));
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            p.process(&f, &m.intrinsics, r.time_ms(i));
            let Some(truth) = r.truth(i) else { continue };
            for h in p.tracked.hands() {
                let Some(l) = h.letter else { continue };
                let d = |t: [f64; 3]| (0..3).map(|k| (t[k] - h.palm_mm[k] as f64).powi(2)).sum::<f64>().sqrt();
                let th = truth.hands.iter().filter_map(|t| t.palm_estimate().map(|p| (t, d(p)))).min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((th, _)) = th.filter(|t| t.1 <= 80.0) else { continue };
                let right = th.letter.as_deref().is_some_and(|s| s.starts_with(l.letter));
                let b = ((l.confidence * 40.0) as usize).min(BANDS - 1);
                bands[b].0 += 1;
                bands[b].1 += usize::from(right);
            }
        }
    }
    for (b, (n, right)) in bands.iter().enumerate() {
        let hi = if b == BANDS - 1 { "1".to_string() } else { format!("{:.3}", (b + 1) as f32 / 40.0) };
        println!("share {:.3}-{hi}: {n} hands, {:.1}% right", b as f32 / 40.0, 100.0 * *right as f64 / (*n).max(1) as f64);
    }
    Ok(())
}

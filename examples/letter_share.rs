//! The letter vote's share against how often it is right: each tracked hand with a letter
//! is paired with the nearest true hand (palm within 80 mm); the letter is right when that
//! hand shows it (a hand showing no letter makes every letter wrong). Prints, per band of
//! the vote's confidence (the share, or the calibrated map of a calibrated forest), the hands
//! and the share right; then the letter gestures that began and how many were right.
//! `cargo run --release --example letter_share -- SEQ...` (`FOREST=FILE` for another forest)
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;

fn main() -> anyhow::Result<()> {
    const BANDS: usize = 20;
    let mut bands = [(0usize, 0usize); BANDS];
    let (mut events, mut events_right) = (0usize, 0usize);
    let forest = match std::env::var_os("FOREST") {
        Some(f) => Some(std::sync::Arc::new(touchless::forest::Forest::load(std::path::Path::new(&f))?)),
        None => None,
    };
    for path in std::env::args().skip(1) {
        let mut r = depth::open(&path)?;
        let m = r.meta().clone();
        let mut p = Pipeline::new(EngineConfig::default().for_sensor(m.min_range_mm()));
        if let Some(f) = &forest {
            p.engine.set_forest(f.clone());
        }
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            p.process(&f, &m.intrinsics, r.time_ms(i));
            let Some(truth) = r.truth(i) else { continue };
            for e in p.events.iter().filter(|e| e.kind == touchless_gestures::Kind::Letter && e.phase == touchless_gestures::Phase::Begin) {
                let Some(h) = e.hands.as_slice().first().and_then(|id| p.tracked.hands().iter().find(|h| h.id == *id)) else { continue };
                let d = |t: [f64; 3]| (0..3).map(|k| (t[k] - h.palm_mm[k] as f64).powi(2)).sum::<f64>().sqrt();
                let th = truth.hands.iter().filter_map(|t| t.palm_estimate().map(|p| (t, d(p)))).min_by(|a, b| a.1.total_cmp(&b.1));
                events += 1;
                events_right += usize::from(
                    th.is_some_and(|(t, dist)| dist <= 80.0 && t.letter.as_deref().zip(e.letter).is_some_and(|(s, l)| s.starts_with(l))),
                );
            }
            for h in p.tracked.hands() {
                let Some(l) = h.letter else { continue };
                let d = |t: [f64; 3]| (0..3).map(|k| (t[k] - h.palm_mm[k] as f64).powi(2)).sum::<f64>().sqrt();
                let th = truth.hands.iter().filter_map(|t| t.palm_estimate().map(|p| (t, d(p)))).min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((th, _)) = th.filter(|t| t.1 <= 80.0) else { continue };
                let right = th.letter.as_deref().is_some_and(|s| s.starts_with(l.letter));
                let b = ((l.confidence * BANDS as f32) as usize).min(BANDS - 1);
                bands[b].0 += 1;
                bands[b].1 += usize::from(right);
            }
        }
    }
    println!("letter gestures begun: {events}, right {events_right}");
    for (b, (n, right)) in bands.iter().enumerate() {
        let (lo, hi) = (b as f32 / BANDS as f32, (b + 1) as f32 / BANDS as f32);
        println!("confidence {lo:.2}-{hi:.2}: {n} hands, {:.1}% right", 100.0 * *right as f64 / (*n).max(1) as f64);
    }
    Ok(())
}

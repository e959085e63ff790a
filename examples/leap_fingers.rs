//! How often the LeapJS endpoint's finger `type` is the finger's true identity: each tracked
//! tip, encoded as a Leap pointable, is paired with the nearest true scored tip (within 25 mm)
//! and its type compared with that finger. Until the model fit supplies identities, the type
//! comes from the tip's place about the palm.
//! `cargo run --release --example leap_fingers -- SEQ...` prints per sequence and pooled.
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;
use touchless::protocol::leap_json::{LeapEncoder, LeapSpace};

fn main() -> anyhow::Result<()> {
    let (mut all, mut all_right) = (0usize, 0usize);
    let mut confusion = [[0usize; 5]; 5];
    for path in std::env::args().skip(1) {
        let mut r = depth::open(&path)?;
        let m = r.meta().clone();
        let config = EngineConfig::default().for_sensor(m.min_range_mm());
        let mut p = Pipeline::new(config);
        let mut enc = LeapEncoder::default();
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        let (mut n, mut right) = (0usize, 0usize);
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            let t = r.time_ms(i);
            p.process(&f, &m.intrinsics, t);
            let hands = p.tracked.hands();
            let json: serde_json::Value =
                serde_json::from_str(&enc.frame(i as u64, t, 30.0, hands, &LeapSpace::default(), &config.gestures))?;
            let Some(truth) = r.truth(i) else { continue };
            for h in hands {
                for tip in &h.tips {
                    let Some(ty) =
                        json["pointables"].as_array().and_then(|a| a.iter().find(|q| q["id"] == tip.id)).and_then(|q| q["type"].as_u64())
                    else {
                        continue;
                    };
                    let d = |a: [f64; 3]| {
                        ((a[0] - tip.pos_mm[0] as f64).powi(2)
                            + (a[1] - tip.pos_mm[1] as f64).powi(2)
                            + (a[2] - tip.pos_mm[2] as f64).powi(2))
                        .sqrt()
                    };
                    let best =
                        truth.hands.iter().flat_map(|th| th.scored_tips()).map(|(fi, pos)| (fi, d(pos))).min_by(|a, b| a.1.total_cmp(&b.1));
                    if let Some((fi, _)) = best.filter(|b| b.1 <= 25.0) {
                        n += 1;
                        right += usize::from(fi as u64 == ty);
                        confusion[fi][ty as usize] += 1;
                    }
                }
            }
        }
        println!("{path}: {right} of {n} tips typed as their finger ({:.1}%)", 100.0 * right as f64 / n.max(1) as f64);
        all += n;
        all_right += right;
    }
    println!("pooled: {all_right} of {all} ({:.1}%)", 100.0 * all_right as f64 / all.max(1) as f64);
    println!("true finger (rows, thumb first) against type (columns): {confusion:?}");
    Ok(())
}

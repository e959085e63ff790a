//! Dump candidate features with a label (true tip within 12 mm or not) as CSV:
//! `cargo run --release --example features -- SEQ... > features.csv`.

use touchless::depth::{self, DepthFrame};
use touchless::engine::{Engine, EngineConfig};
use touchless::track::TrackedFrame;

fn main() -> anyhow::Result<()> {
    println!("seq,frame,verdict,is_tip,radius,euclid,from_centre,geodesic,neck,penalty,z,arm,palm_z");
    let mut cfg = EngineConfig::default();
    // Record every candidate's features, whatever the thresholds.
    cfg.fingertips.fist_factor = 0.0;
    cfg.fingertips.neck_factor = 100.0;
    cfg.fingertips.wrist_threshold = 2.0;
    cfg.fingertips.prominence_factor = 0.0;
    for seq in std::env::args().skip(1) {
        let mut r = depth::open(&seq)?;
        let m = r.meta().clone();
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        let mut e = Engine::new(cfg);
        let mut out = TrackedFrame::default();
        for i in (0..r.len()).step_by(2) {
            r.read_frame(i, &mut f)?;
            e.process(&f, &m.intrinsics, r.time_ms(i), &mut out);
            let Some(t) = r.truth(i) else { continue };
            let tips: Vec<[f64; 3]> = t.hands.iter().flat_map(|h| h.scored_tips().map(|(_, p)| p)).collect();
            for o in e.observations() {
                for c in &o.candidates {
                    let near = tips.iter().any(|p| {
                        ((c.pos_mm[0] as f64 - p[0]).powi(2) + (c.pos_mm[1] as f64 - p[1]).powi(2) + (c.pos_mm[2] as f64 - p[2]).powi(2))
                            .sqrt()
                            < 12.0
                    });
                    println!(
                        "{},{i},{:?},{},{:.1},{:.1},{:.1},{:.1},{:.1},{:.2},{:.0},{:.1},{:.0}",
                        seq.rsplit('/').next().unwrap_or(""),
                        c.verdict,
                        near as u8,
                        o.hand.facts.palm_radius_mm,
                        c.euclid_mm,
                        c.from_centre_mm,
                        c.geodesic_mm,
                        c.neck_mm,
                        c.wrist_penalty,
                        c.pos_mm[2],
                        o.arm_radius_mm.unwrap_or(-1.0),
                        o.hand.palm_mm[2]
                    );
                }
            }
        }
    }
    Ok(())
}

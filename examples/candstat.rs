//! Features of every candidate the detector judged a tip or asked the forest about (its
//! verdict and the forest's part shares last), one line per candidate, with
//! whether a scored truth tip lies within 10 mm (`TP`) or not (`FP`, with the nearest truth
//! finger's straightness): `cargo run --release --example candstat -- SEQ...`.
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::fingertips::{Detector, HandObservation, Verdict};
use touchless::segment::{Segmentation, Segmenter};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn d3(a: [f32; 3], b: [f64; 3]) -> f64 {
    dist(a.map(f64::from), b)
}

fn main() -> anyhow::Result<()> {
    for seq in std::env::args().skip(1) {
        let mut r = depth::open(&seq)?;
        let m = r.meta().clone();
        let cfg = match std::env::var("TL_CONFIG") {
            Ok(p) => EngineConfig::from_toml(&std::fs::read_to_string(p)?).map_err(anyhow::Error::msg)?,
            Err(_) => EngineConfig::default(),
        }
        .for_sensor(m.min_range_mm());
        let mut seg = Segmenter::new(cfg.segment);
        let mut s = Segmentation::default();
        let mut det = Detector::new(cfg.fingertips);
        det.set_forest(touchless::forest::stage::shipped().filter(|_| cfg.forest.enabled));
        let mut obs: Vec<HandObservation> = Vec::new();
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            seg.run(&f, &m.intrinsics, &mut s);
            let truth = r.truth(i);
            for b in s.blobs.clone() {
                let mut n = 0;
                det.run(&s, f.depth_mm(), &m.intrinsics, &b, &mut obs, &mut n);
                for o in &obs[..n] {
                    let ntips = o.hand.tips.len();
                    for c in o.candidates.iter().filter(|c| c.verdict == Verdict::Tip || c.part_shares.iter().sum::<f32>() > 0.0) {
                        let mut best = (f64::INFINITY, false, 0usize, f64::NAN);
                        if let Some(t) = &truth {
                            for h in &t.hands {
                                let Some(j) = &h.joints else { continue };
                                for fi in 0..5 {
                                    let tip = j[4 + 4 * fi];
                                    let Some(tp) = tip else { continue };
                                    let dd = d3(c.pos_mm, tp);
                                    if dd < best.0 {
                                        let seg: Vec<_> = (0..4).filter_map(|s| j[1 + 4 * fi + s]).collect();
                                        let st = if seg.len() == 4 {
                                            let l: f64 = (0..3).map(|s| dist(seg[s], seg[s + 1])).sum();
                                            dist(seg[0], seg[3]) / l
                                        } else {
                                            f64::NAN
                                        };
                                        let scored = h.scored_tips().any(|(k, _)| k == fi);
                                        best = (dd, scored, fi, st);
                                    }
                                }
                            }
                        }
                        let tp = best.0 <= 10.0 && best.1;
                        println!(
                            "{} {} {} geo {:.1} cen {:.1} euc {:.1} neck {:.1} pen {:.2} pr {:.1} ar {:.1} dz {:.1} hz {:.1} ext {:.1} n {} part {} near {:.1} fin {} st {:.3} cos {:.2} {:?} shares {:.3} {:.3} {:.3} {:.3} {:.3}",
                            seq.rsplit('/').next().unwrap_or(""),
                            i,
                            if tp { "TP" } else { "FP" },
                            c.geodesic_mm,
                            c.from_centre_mm,
                            c.euclid_mm,
                            c.neck_mm,
                            c.wrist_penalty,
                            o.hand.facts.palm_radius_mm,
                            o.arm_radius_mm.unwrap_or(-1.0),
                            c.pos_mm[2] - o.hand.palm_mm[2],
                            c.pos_mm[2] - o.hand.facts.depth_mm,
                            o.hand.facts.extent_mm,
                            ntips,
                            o.hand.facts.partial as u8,
                            best.0,
                            best.2,
                            best.3,
                            o.arm_dir_px.map_or(9.0, |a| {
                                let (dx, dy) = (c.px[0] - o.hand.palm_px[0], c.px[1] - o.hand.palm_px[1]);
                                -(dx * a[0] + dy * a[1]) / (dx * dx + dy * dy).sqrt().max(1e-3)
                            }),
                            c.verdict,
                            c.part_shares[0],
                            c.part_shares[1],
                            c.part_shares[2],
                            c.part_shares[3],
                            c.part_shares[4]
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

//! Why are truth tips missed? For each scored truth tip without an output within 10 mm,
//! report the verdict of the nearest detector candidate (within 15 mm), or "none".
//! `cargo run --release --example diagnose -- SEQ...` (`TL_CONFIG=FILE` reads an engine
//! configuration).

use std::collections::BTreeMap;

use touchless::depth::{self, DepthFrame};
use touchless::engine::{Engine, EngineConfig};
use touchless::track::TrackedFrame;

fn d(a: [f32; 3], b: [f64; 3]) -> f64 {
    ((a[0] as f64 - b[0]).powi(2) + (a[1] as f64 - b[1]).powi(2) + (a[2] as f64 - b[2]).powi(2)).sqrt()
}

fn main() -> anyhow::Result<()> {
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
    for seq in std::env::args().skip(1) {
        let mut r = depth::open(&seq)?;
        let m = r.meta().clone();
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        let cfg = match std::env::var("TL_CONFIG") {
            Ok(p) => EngineConfig::from_toml(&std::fs::read_to_string(p)?).map_err(anyhow::Error::msg)?,
            Err(_) => EngineConfig::default(),
        };
        let mut e = Engine::new(cfg.for_sensor(m.min_range_mm()));
        let mut out = TrackedFrame::default();
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            e.process(&f, &m.intrinsics, r.time_ms(i), &mut out);
            let Some(t) = r.truth(i) else { continue };
            // Outputs that match no scored tip (the precision's losses): the nearest truth
            // joint of any hand, when within 20 mm (`FP=1`).
            if std::env::var("FP").is_ok() {
                for o in out.hands().iter().flat_map(|h| h.tips.iter()) {
                    if t.hands.iter().flat_map(|h| h.scored_tips()).any(|(_, tip)| d(o.pos_mm, tip) <= 10.0) {
                        continue;
                    }
                    let near = t
                        .hands
                        .iter()
                        .flat_map(|h| h.joints.iter().flatten().enumerate())
                        .filter_map(|(j, p)| p.map(|p| (j, d(o.pos_mm, p))))
                        .min_by(|a, b| a.1.total_cmp(&b.1));
                    let key = match near {
                        Some((j, dd)) if dd <= 20.0 => format!("fp joint {j:02}"),
                        _ => "fp far from every joint".to_string(),
                    };
                    if std::env::var("SHOW").is_ok_and(|s| key.ends_with(&s)) {
                        println!("{seq} frame {i} {key} at {:?}", o.px);
                    }
                    *tally.entry(key).or_default() += 1;
                }
            }
            for h in &t.hands {
                for (fi, tip) in h.scored_tips() {
                    let hit = out.hands().iter().flat_map(|h| h.tips.iter()).any(|o| d(o.pos_mm, tip) <= 10.0);
                    if hit {
                        continue;
                    }
                    let mut best: Option<(f64, String)> = None;
                    for o in e.observations() {
                        for c in &o.candidates {
                            let dd = d(c.pos_mm, tip);
                            if dd < 15.0 && best.as_ref().is_none_or(|b| dd < b.0) {
                                best = Some((dd, format!("{:?}", c.verdict)));
                            }
                        }
                    }
                    let key = match best {
                        Some((dd, v)) if v == "Tip" => {
                            // With `DIST=1`: how far the candidate and the nearest output lie.
                            if std::env::var("DIST").is_ok() {
                                let o =
                                    out.hands().iter().flat_map(|h| h.tips.iter()).map(|o| d(o.pos_mm, tip)).fold(f64::INFINITY, f64::min);
                                println!("{seq} frame {i} finger {fi} candidate {dd:.1} mm, output {o:.1} mm");
                            }
                            format!("f{fi} detected-but-not-output")
                        }
                        Some((_, v)) => format!("f{fi} rejected:{v}"),
                        None if e.observations().is_empty() => format!("f{fi} no-hand"),
                        None => {
                            // Is the tip in a blob at all (a blob pixel within 6 px of it)?
                            let sg = e.segmentation();
                            let w = sg.width as i64;
                            let px = m.intrinsics.image_from_camera([tip[0] as f32, tip[1] as f32, tip[2] as f32]);
                            let inside = px.is_some_and(|[u, v]| {
                                sg.pixels
                                    .iter()
                                    .any(|&p| ((p as i64 % w) as f32 - u).abs() <= 6.0 && ((p as i64 / w) as f32 - v).abs() <= 6.0)
                            });
                            format!("f{fi} no-candidate{}", if inside { "" } else { "-not-in-blob" })
                        }
                    };
                    if std::env::var("SHOW").is_ok_and(|s| key.ends_with(&s))
                        && i % std::env::var("EVERY").ok().and_then(|s| s.parse().ok()).unwrap_or(17) == 0
                    {
                        println!("{seq} frame {i} finger {fi} tip {tip:?}");
                    }
                    *tally.entry(key).or_default() += 1;
                }
            }
        }
    }
    for (k, v) in tally {
        println!("{v:6} {k}");
    }
    Ok(())
}

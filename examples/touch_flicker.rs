//! Touch flicker: over each sequence, how many touches go up and come back down, with the
//! same id or another within 5% of the screen, within 150 ms, as clients would see a tap.
//! `cargo run --release --example touch_flicker -- SEQ...` prints, per sequence, the
//! touch-downs and those flickers: the same id back at the same place (within 5%), the same
//! id elsewhere, a new id at the same place; and for the same ids, whether the tracker still
//! reported the tip when its touch was lifted (so the touch left the interaction box).
//! `VERBOSE=1` prints each flicker; `GRACE_MS`, `TAKEOVER_MM` and `EDGE_MARGIN`
//! set the touch keys.
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;
use touchless_gestures::TouchPhase;

fn main() -> anyhow::Result<()> {
    for path in std::env::args().skip(1) {
        let mut r = depth::open(&path)?;
        let m = r.meta().clone();
        let mut config = EngineConfig::default().for_sensor(m.min_range_mm());
        if let Some(g) = std::env::var("GRACE_MS").ok().and_then(|v| v.parse().ok()) {
            config.gestures.touch.grace_ms = g;
        }
        if let Some(r) = std::env::var("TAKEOVER_MM").ok().and_then(|v| v.parse().ok()) {
            config.gestures.touch.takeover_mm = r;
        }
        if let Some(m) = std::env::var("EDGE_MARGIN").ok().and_then(|v| v.parse().ok()) {
            config.gestures.touch.edge_margin = m;
        }
        let mut p = Pipeline::new(config);
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        // Lifts: (time, id, x, y).
        let mut ups: Vec<(f64, u32, f32, f32, bool)> = Vec::new();
        let (mut downs, mut same_place, mut same_id, mut near, mut tracked_at_lift) = (0, 0, 0, 0, 0);
        let verbose = std::env::var_os("VERBOSE").is_some();
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            let t = r.time_ms(i);
            p.process(&f, &m.intrinsics, t);
            for tc in &p.touches {
                match tc.phase {
                    TouchPhase::Up => {
                        let tracked = p.tracked.hands().iter().any(|h| h.tips.iter().any(|tip| tip.id == tc.id));
                        ups.push((t, tc.id, tc.x, tc.y, tracked))
                    }
                    TouchPhase::Down => {
                        downs += 1;
                        let recent = ups.iter().filter(|u| t - u.0 <= 150.0);
                        let close = |u: &&(f64, u32, f32, f32, bool)| (u.2 - tc.x).hypot(u.3 - tc.y) <= 0.05;
                        if let Some(u) = recent.clone().find(|u| u.1 == tc.id) {
                            if close(&u) {
                                same_place += 1;
                            } else {
                                same_id += 1;
                            }
                            tracked_at_lift += usize::from(u.4);
                            if verbose {
                                println!("  frame {i}: id {} back after {:.0} ms, from ({:.3}, {:.3}) to ({:.3}, {:.3}), z {:.3}, tracked at the lift: {}", tc.id, t - u.0, u.2, u.3, tc.x, tc.y, tc.z, u.4);
                            }
                        } else if let Some(u) = recent.into_iter().find(|u| close(u)) {
                            near += 1;
                            if verbose {
                                println!(
                                    "  frame {i}: new id {} at ({:.3}, {:.3}), {:.0} ms after id {} was lifted (tracked then: {})",
                                    tc.id,
                                    tc.x,
                                    tc.y,
                                    t - u.0,
                                    u.1,
                                    u.4
                                );
                            }
                        }
                    }
                    TouchPhase::Move => {}
                }
            }
            ups.retain(|u| t - u.0 <= 150.0);
        }
        println!(
            "{path}: {downs} touch-downs; within 150 ms of a lift: {same_place} the same id within 5%, {same_id} the same id farther, {near} a new id within 5%; {tracked_at_lift} of the same ids were still tracked when lifted"
        );
    }
    Ok(())
}

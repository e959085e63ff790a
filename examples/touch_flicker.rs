//! Touch flicker: over each sequence, how many touches go up and come back down, with the
//! same id or another within 5% of the screen, within 150 ms, as clients would see a tap.
//! `cargo run --release --example touch_flicker -- SEQ...` prints, per sequence, the
//! touch-downs and those flickers.
use touchless::depth::{self, DepthFrame};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;
use touchless_gestures::TouchPhase;

fn main() -> anyhow::Result<()> {
    for path in std::env::args().skip(1) {
        let mut r = depth::open(&path)?;
        let m = r.meta().clone();
        let mut p = Pipeline::new(EngineConfig::default().for_sensor(m.min_range_mm()));
        let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
        // Lifts: (time, id, x, y).
        let mut ups: Vec<(f64, u32, f32, f32)> = Vec::new();
        let (mut downs, mut same_id, mut near) = (0, 0, 0);
        for i in 0..r.len() {
            r.read_frame(i, &mut f)?;
            let t = r.time_ms(i);
            p.process(&f, &m.intrinsics, t);
            for tc in &p.touches {
                match tc.phase {
                    TouchPhase::Up => ups.push((t, tc.id, tc.x, tc.y)),
                    TouchPhase::Down => {
                        downs += 1;
                        let recent = ups.iter().filter(|u| t - u.0 <= 150.0);
                        if recent.clone().any(|u| u.1 == tc.id) {
                            same_id += 1;
                        } else if recent.into_iter().any(|u| (u.2 - tc.x).hypot(u.3 - tc.y) <= 0.05) {
                            near += 1;
                        }
                    }
                    TouchPhase::Move => {}
                }
            }
            ups.retain(|u| t - u.0 <= 150.0);
        }
        println!("{path}: {downs} touch-downs, {same_id} back with the same id within 150 ms, {near} with a new id within 5% and 150 ms");
    }
    Ok(())
}

//! Median time per frame of `Engine::process` over each sequence, its frames decoded into
//! memory first (no I/O between frames), `REPS` passes (5) with a fresh engine each:
//! `cargo run --release --example frametime -- SEQ...` prints one median (ms) per sequence.
//! For comparing two builds, run them interleaved (`taskset -c 1` steadies it a little).
//! `TL_CONFIG=FILE` reads an engine configuration.
use touchless::depth::{self, DepthFrame};
use touchless::engine::{Engine, EngineConfig};
use touchless::track::TrackedFrame;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let config = match std::env::var("TL_CONFIG") {
        Ok(p) => EngineConfig::from_toml(&std::fs::read_to_string(p)?).map_err(anyhow::Error::msg)?,
        Err(_) => EngineConfig::default(),
    };
    let reps: usize = std::env::var("REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(5);
    for path in &args[1..] {
        let mut r = depth::open(path)?;
        let m = r.meta().clone();
        let mut frames = Vec::new();
        for i in 0..r.len() {
            let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
            r.read_frame(i, &mut f)?;
            frames.push((f, r.time_ms(i)));
        }
        let mut times = Vec::new();
        for _ in 0..reps {
            let mut e = Engine::new(config.for_sensor(m.min_range_mm()));
            let mut out = TrackedFrame::default();
            for (f, t) in &frames {
                let t0 = std::time::Instant::now();
                e.process(f, &m.intrinsics, *t, &mut out);
                times.push(t0.elapsed().as_nanos() as u64);
            }
        }
        times.sort_unstable();
        let med = times[times.len() / 2];
        print!("{:.4} ", med as f64 / 1e6);
    }
    println!();
    Ok(())
}

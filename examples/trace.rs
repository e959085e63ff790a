//! Print what each stage found per frame: `cargo run --example trace -- SEQ [FROM TO]`.

use touchless::depth::{self, DepthFrame};
use touchless::engine::{Engine, EngineConfig};
use touchless::track::TrackedFrame;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mut r = depth::open(&args[1])?;
    let from: usize = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let to: usize = args.get(3).map_or(Ok(r.len()), |s| s.parse())?;
    let m = r.meta().clone();
    let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
    let cfg = match std::env::var("TL_CONFIG") {
        Ok(p) => EngineConfig::from_toml(&std::fs::read_to_string(p)?).map_err(anyhow::Error::msg)?,
        Err(_) => EngineConfig::default(),
    };
    let mut e = Engine::new(cfg.for_sensor(m.min_range_mm()));
    let mut out = TrackedFrame::default();
    for i in 0..to.min(r.len()) {
        r.read_frame(i, &mut f)?;
        e.process(&f, &m.intrinsics, r.time_ms(i), &mut out);
        if i >= from {
            let s = e.segmentation();
            // Per observation: tips seen, fingers running off the image, closed, reach (mm).
            let obs: Vec<(usize, u8, bool, i32)> = e
                .observations()
                .iter()
                .map(|o| (o.hand.tips.len(), o.hand.facts.border_tips, o.hand.facts.closed, o.hand.facts.extent_mm.round() as i32))
                .collect();
            let hands: Vec<(u32, usize)> = out.hands().iter().map(|h| (h.id, h.tips.len())).collect();
            println!(
                "{i}: body {:?} cut {:.0} blobs {} obs (tips, border, closed, reach) {:?} -> hands {:?}",
                s.body_mm,
                s.cut_mm,
                s.blobs.len(),
                obs,
                hands
            );
        }
    }
    Ok(())
}

//! Draw what the fingertip detector sees on one frame of a sequence:
//! `cargo run --example inspect -- SEQ FRAME OUT.png`.
//! Grey: depth; blue tint: blob; red tint: forearm nodes; white ring: palm circle;
//! candidates: green tip, red fist, blue wrist, magenta forearm, yellow weak, cyan
//! duplicate, orange border, dark green not distal (the forest's labels); white crosses:
//! truth tips (extended and visible).
//! The segmenter is fresh for the frame (no body seen before); with `WARM=1` it first sees
//! the frames before it, as `touchless track` does. `TL_CONFIG=FILE` reads an engine
//! configuration; `EXITS=1` prints each blob's exit pixels; `GEO=FILE` appends each node's
//! pixel and its geodesic distances from the palm centre and from the search's sources, for
//! every hand of the frame.

use touchless::depth::{self, DepthFrame};
use touchless::fingertips::{Detector, HandObservation, Verdict};
use touchless::segment::{Segmentation, Segmenter};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 4, "usage: inspect SEQ FRAME OUT.png");
    let mut r = depth::open(&args[1])?;
    let i: usize = args[2].parse()?;
    let m = r.meta().clone();
    let mut f = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
    r.read_frame(i, &mut f)?;
    let k = m.intrinsics;
    let cfg = match std::env::var("TL_CONFIG") {
        Ok(p) => touchless::engine::EngineConfig::from_toml(&std::fs::read_to_string(p)?).map_err(anyhow::Error::msg)?,
        Err(_) => touchless::engine::EngineConfig::default(),
    }
    .for_sensor(m.min_range_mm());
    let mut seg = Segmenter::new(cfg.segment);
    let mut s = Segmentation::default();
    if std::env::var_os("WARM").is_some() {
        for j in 0..i {
            r.read_frame(j, &mut f)?;
            seg.run(&f, &k, &mut s);
        }
        r.read_frame(i, &mut f)?;
    }
    seg.run(&f, &k, &mut s);
    let (w, h) = (m.width as usize, m.height as usize);
    let mut rgb = vec![0u8; w * h * 3];
    let (lo, hi) = f.depth_range_mm().unwrap_or((0.0, 1.0));
    for p in 0..w * h {
        let z = f.depth_mm().at(p);
        let g = if z > 0.0 { (255.0 * (1.0 - (z - lo) / (hi - lo).max(1.0))) as u8 } else { 0 };
        rgb[3 * p..3 * p + 3].copy_from_slice(&[g / 2, g / 2, if z > 0.0 { g / 2 } else { 60 }]);
    }
    for &p in &s.pixels {
        rgb[3 * p as usize + 2] = 220;
    }
    for &p in &s.exits {
        rgb[3 * p as usize..3 * p as usize + 3].copy_from_slice(&[255, 220, 0]);
    }
    let put = |rgb: &mut Vec<u8>, u: f32, v: f32, c: [u8; 3], rad: i32| {
        for dv in -rad..=rad {
            for du in -rad..=rad {
                let (x, y) = (u.round() as i32 + du, v.round() as i32 + dv);
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    let o = 3 * (y as usize * w + x as usize);
                    rgb[o..o + 3].copy_from_slice(&c);
                }
            }
        }
    };
    let mut det = Detector::new(cfg.fingertips);
    det.set_forest(touchless::forest::stage::shipped().filter(|_| cfg.forest.enabled));
    let mut obs: Vec<HandObservation> = Vec::new();
    println!("body {:?} cut {} blobs {}", s.body_mm, s.cut_mm, s.blobs.len());
    for b in s.blobs.clone() {
        let mut n = 0;
        det.run(&s, f.depth_mm(), &k, &b, &mut obs, &mut n);
        for obs in &obs[..n] {
            if let Ok(path) = std::env::var("GEO") {
                let mut text = String::new();
                for (px, a, b) in det.debug_geo() {
                    text += &format!("{} {} {:.1} {:.1}\n", px[0], px[1], a, b);
                }
                let mut old = std::fs::read_to_string(&path).unwrap_or_default();
                old += &text;
                std::fs::write(path, old)?;
            }
            if let Ok(path) = std::env::var("NODES") {
                let mut text = String::new();
                for (px, de, r) in det.debug_node_fields() {
                    text += &format!("{} {} {:.1} {:.1} {:.0}\n", px[0], px[1], de, r, px[2]);
                }
                let mut old = std::fs::read_to_string(&path).unwrap_or_default();
                old += &text;
                old += "END\n";
                std::fs::write(path, old)?;
            }
            for (px, fore) in det.debug_nodes() {
                if fore {
                    put(&mut rgb, px[0], px[1], [200, 40, 40], 0);
                }
            }
            let rp = obs.hand.facts.palm_radius_mm * k.fx as f32 / obs.hand.palm_mm[2].max(1.0);
            for a in 0..90 {
                let t = a as f32 / 90.0 * std::f32::consts::TAU;
                put(&mut rgb, obs.hand.palm_px[0] + rp * t.cos(), obs.hand.palm_px[1] + rp * t.sin(), [255, 255, 255], 0);
            }
            put(&mut rgb, obs.hand.palm_px[0], obs.hand.palm_px[1], [255, 255, 255], 1);
            println!(
                "blob area {:.0} mm² z {:.0}-{:.0} exits {} palm r {:.1} mm arm r {:?} mm arm {:?}",
                b.area_mm2,
                b.z_min_mm,
                b.z_max_mm,
                b.exit_range.1 - b.exit_range.0,
                obs.hand.facts.palm_radius_mm,
                obs.arm_radius_mm,
                obs.arm_dir_px
            );
            if std::env::var("EXITS").is_ok() {
                let ex: Vec<_> =
                    s.exits[b.exit_range.0 as usize..b.exit_range.1 as usize].iter().map(|&p| (p as usize % w, p as usize / w)).collect();
                println!("  exits {ex:?}");
            }
            for c in &obs.candidates {
                let col = match c.verdict {
                    Verdict::Tip => [0, 255, 0],
                    Verdict::Fist => [255, 0, 0],
                    Verdict::Wrist => [0, 120, 255],
                    Verdict::Forearm => [255, 0, 255],
                    Verdict::Weak => [255, 255, 0],
                    Verdict::Duplicate => [0, 255, 255],
                    Verdict::Border => [255, 128, 0],
                    Verdict::Surplus => [128, 128, 128],
                    Verdict::TooNear => [128, 0, 255],
                    Verdict::NotDistal => [0, 110, 0],
                };
                put(&mut rgb, c.px[0], c.px[1], col, 1);
                println!(
                    "  {:?} geo {:.0} cen {:.0} pen {:.2} neck {:.1} euclid {:.0} at {:?}",
                    c.verdict, c.geodesic_mm, c.from_centre_mm, c.wrist_penalty, c.neck_mm, c.euclid_mm, c.px
                );
            }
            for t in &obs.hand.tips {
                put(&mut rgb, t.px[0], t.px[1], [0, 255, 0], 0);
                println!("  tip at {:?} {:?} mm", t.px, t.pos_mm.map(|v| (v * 10.0).round() / 10.0));
            }
        }
    }
    if let Some(t) = r.truth(i) {
        for hand in &t.hands {
            for (_, p) in hand.scored_tips() {
                if let Some([u, v]) = k.image_from_camera([p[0] as f32, p[1] as f32, p[2] as f32]) {
                    for d in -3..=3 {
                        put(&mut rgb, u + d as f32, v, [255, 255, 255], 0);
                        put(&mut rgb, u, v + d as f32, [255, 255, 255], 0);
                    }
                }
            }
        }
    }
    // Upscale 2x for viewing.
    let (w2, h2) = (2 * w, 2 * h);
    let mut big = vec![0u8; w2 * h2 * 3];
    for y in 0..h2 {
        for x in 0..w2 {
            let o = 3 * ((y / 2) * w + x / 2);
            big[3 * (y * w2 + x)..3 * (y * w2 + x) + 3].copy_from_slice(&rgb[o..o + 3]);
        }
    }
    touchless::depth::png_io::write_rgb8(std::path::Path::new(&args[3]), w2 as u32, h2 as u32, &big)?;
    Ok(())
}

//! Whatever a frame holds, the engine does not panic and reports only finite numbers:
//! random frames, all-zero and all-saturated frames, a single valid pixel, huge depth
//! jumps, a hand filling the whole image, sizes that disagree with the buffer, and NaN
//! scales.

use proptest::prelude::*;

use touchless::depth::{DepthFrame, Intrinsics};
use touchless::engine::{Engine, EngineConfig};
use touchless::track::TrackedFrame;

fn check(engine: &mut Engine, f: &DepthFrame, k: &Intrinsics, t: f64) {
    let mut out = TrackedFrame::default();
    engine.process(f, k, t, &mut out);
    for h in out.hands() {
        assert!(h.palm_mm.iter().all(|v| v.is_finite()), "palm {:?}", h.palm_mm);
        for tip in &h.tips {
            assert!(tip.pos_mm.iter().chain(tip.px.iter()).all(|v| v.is_finite()), "tip {tip:?}");
        }
    }
}

fn k_for(w: u32, h: u32) -> Intrinsics {
    Intrinsics { fx: w as f64 * 0.75, fy: w as f64 * 0.75, cx: w as f64 / 2.0, cy: h as f64 / 2.0 }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_frames_never_panic(w in 1u32..96, h in 1u32..72, seed in any::<u64>(), mode in 0u8..6) {
        let n = (w * h) as usize;
        let mut x = seed | 1;
        let mut next = move || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; x };
        let raw: Vec<u16> = (0..n).map(|i| match mode {
            0 => next() as u16,                                   // noise over the whole range
            1 => 0,                                               // nothing seen
            2 => u16::MAX,                                        // saturated
            3 => if i == n / 2 { 500 } else { 0 },                // a single valid pixel
            4 => if next() % 2 == 0 { 300 } else { 6000 },        // huge jumps everywhere
            _ => 350 + (next() % 20) as u16,                      // a "hand" filling the image
        }).collect();
        let mut engine = Engine::new(EngineConfig::default());
        let k = k_for(w, h);
        for t in 0..3 {
            check(&mut engine, &DepthFrame { width: w, height: h, raw: raw.clone(), scale_mm: 1.0 }, &k, t as f64 * 33.0);
        }
    }
}

#[test]
fn inconsistent_frames_and_intrinsics_do_not_panic() {
    let mut e = Engine::new(EngineConfig::default());
    let k = k_for(320, 240);
    // Buffer shorter and longer than width x height, NaN and zero scales, bad intrinsics.
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 100], scale_mm: 1.0 }, &k, 0.0);
    check(&mut e, &DepthFrame { width: 10, height: 10, raw: vec![400; 10_000], scale_mm: 1.0 }, &k, 1.0);
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 76_800], scale_mm: f32::NAN }, &k, 2.0);
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 76_800], scale_mm: 0.0 }, &k, 3.0);
    let bad = Intrinsics { fx: f64::NAN, fy: 0.0, cx: 1.0, cy: 1.0 };
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 76_800], scale_mm: 1.0 }, &bad, 4.0);
    // Time going backwards or standing still.
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 76_800], scale_mm: 1.0 }, &k, -50.0);
    check(&mut e, &DepthFrame { width: 320, height: 240, raw: vec![400; 76_800], scale_mm: 1.0 }, &k, f64::NAN);
}

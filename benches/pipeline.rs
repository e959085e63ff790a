//! Per-stage and whole-pipeline benchmarks of fingertip tracking on rendered frames:
//! one hand at 320x240 (time-of-flight model; a hand at arm's length, and one pushed
//! nearer the sensor) and four hands at 640x480 (Kinect model).
//! Targets: ≤ 0.25 ms per hand per frame at 320x240, four hands at 640x480
//! within 2 ms, single thread.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use touchless::depth::{DepthFrame, Intrinsics};
use touchless::engine::{Engine, EngineConfig};
use touchless::fingertips::{Detector, FingertipConfig, HandObservation, TipVerdict};
use touchless::segment::{SegmentConfig, Segmentation, Segmenter};
use touchless::synth::sensor::SensorKind;
use touchless::track::TrackedFrame;

fn frames(name: &str, kind: SensorKind, n: usize) -> (Vec<DepthFrame>, Intrinsics) {
    touchless::synth::sample_frames(name, kind, 9, n).expect("built-in script")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("pipeline");
    // One cut for every hand (the segmentation before per-candidate cuts, one flood fill
    // instead of two), benched beside the default for the ratio.
    let one_cut = SegmentConfig { body_margin_mm: 80.0, near_body_margin_mm: 80.0, ..Default::default() };
    // The push script's hand comes nearer the sensor (228 mm at the closest in these frames,
    // 1.6 times the counting hand's lattice points on average): the per-hand cost grows with
    // the hand's size in the image.
    let scenes = [
        ("1hand-320x240", "counting", SensorKind::Tof),
        ("1hand-near-320x240", "push", SensorKind::Tof),
        ("4hands-640x480", "two-users", SensorKind::Kinect),
    ];
    for (label, name, kind) in scenes {
        let (fs, k) = frames(name, kind, 60);
        let mut seg = Segmenter::new(SegmentConfig::default());
        let mut sgm = Segmentation::default();
        let mut i = 0;
        g.bench_function(format!("segment/{label}"), |b| {
            b.iter(|| {
                i = (i + 1) % fs.len();
                seg.run(black_box(&fs[i]), &k, &mut sgm);
            })
        });
        let mut one = Segmenter::new(one_cut);
        g.bench_function(format!("segment-one-cut/{label}"), |b| {
            b.iter(|| {
                i = (i + 1) % fs.len();
                one.run(black_box(&fs[i]), &k, &mut sgm);
            })
        });
        // Fingertips per blob, on pre-segmented frames.
        let mut segs = Vec::new();
        for f in &fs {
            let mut s = Segmentation::default();
            seg.run(f, &k, &mut s);
            segs.push((s, f));
        }
        // The rules alone, then the forest's labels judging the extrema (the default).
        let mut obs: Vec<HandObservation> = Vec::new();
        let mut j = 0;
        for (name, forest) in [("fingertips-all-hands", None), ("fingertips-labels-all-hands", touchless::forest::stage::shipped())] {
            let mut det = Detector::new(FingertipConfig::default());
            det.set_forest(forest);
            g.bench_function(format!("{name}/{label}"), |b| {
                b.iter(|| {
                    j = (j + 1) % segs.len();
                    let (s, z) = &segs[j];
                    let mut n = 0;
                    for blob in &s.blobs {
                        det.run(s, z.depth_mm(), &k, blob, &mut obs, &mut n);
                    }
                    black_box(n)
                })
            });
        }
        // The whole engine: with the rules alone, as it ships, with one cut for every hand,
        // and with the finer segmentation lattice (`segment.lattice_px` 2) and the palm rule
        // that goes with it.
        let engines = [
            (
                "engine-frame-rules",
                EngineConfig { fingertips: FingertipConfig { verdict: TipVerdict::Rules, ..Default::default() }, ..Default::default() },
            ),
            ("engine-frame", EngineConfig::default()),
            ("engine-frame-one-cut", EngineConfig { segment: one_cut, ..Default::default() }),
            (
                "engine-frame-lattice-2",
                EngineConfig {
                    segment: SegmentConfig { lattice_px: 2, ..Default::default() },
                    fingertips: FingertipConfig { palm_first: 0.0, ..Default::default() },
                    ..Default::default()
                },
            ),
        ];
        let mut out = TrackedFrame::default();
        let mut t = 0;
        for (name, cfg) in engines {
            let mut e = Engine::new(cfg);
            g.bench_function(format!("{name}/{label}"), |b| {
                b.iter(|| {
                    t += 1;
                    e.process(black_box(&fs[t % fs.len()]), &k, t as f64 * 33.3, &mut out);
                    black_box(out.hands().len())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

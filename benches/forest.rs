//! Hand-part forest inference: labelling one hand's pixels (the target: 3000 pixels
//! with three trees of depth 20 in at most 0.2 ms on one core). The forest is the one in
//! `FOREST=FILE` when set, else three depth-20 trees trained here on a few frames (their
//! paths are as long as a full forest's, which is what labelling costs).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

use touchless::forest::train::{train, TrainConfig};
use touchless::forest::{data, Forest, Image};

fn bench(c: &mut Criterion) {
    let frames = data::render(&["arm-bottom", "letters"], 40, 5).expect("render");
    let forest = match std::env::var("FOREST") {
        Ok(p) => Forest::load(std::path::Path::new(&p)).expect("forest"),
        Err(_) => {
            let cfg = TrainConfig { trees: 3, max_depth: 20, candidates: 40, min_samples: 2, min_gain: 0.0, ..Default::default() };
            train(&frames, &cfg, &|_| {})
        }
    };
    // The frame whose hand is nearest 3000 pixels.
    let f = frames.iter().min_by_key(|f| (f.depth.iter().filter(|&&z| z != 0).count() as i64 - 3000).abs()).expect("a frame");
    let pixels: Vec<u32> = (0..f.depth.len() as u32).filter(|&i| f.depth[i as usize] != 0).collect();
    let n = pixels.len();
    let img = Image { depth: &f.depth, width: f.width, height: f.height, scale_mm: 1.0, fx: f.fx, fy: f.fy, far_mm: f32::INFINITY };
    let mut out = vec![0u8; n];
    let mut g = c.benchmark_group("forest");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(format!("label/{n}px/{}trees", forest.trees()), |b| {
        b.iter(|| forest.label_pixels(black_box(&img), &pixels, &mut out))
    });
    g.bench_function(format!("letter/{n}px/{}trees", forest.trees()), |b| b.iter(|| black_box(forest.letter(black_box(&img)))));
    let mut votes = [0u32; touchless::forest::LETTERS];
    g.bench_function(format!("label_and_vote/{n}px/{}trees", forest.trees()), |b| {
        b.iter(|| forest.label_and_vote(black_box(&img), &pixels, &mut out, &mut votes))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

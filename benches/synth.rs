//! Renderer speed: frames per second for one hand at 320x240 (the target is ≥ 200
//! per core), for two users at 640x480, one hand blended into one surface (with the
//! measured Kinect at 640x480), and forward kinematics alone.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

use touchless::depth::Side;
use touchless::hand::{HandPose, HandShape};
use touchless::synth::library::builtin;
use touchless::synth::sensor::{Profile, SensorKind, SensorModel};
use touchless::synth::Synth;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("synth");
    g.throughput(Throughput::Elements(1));
    let cases = [
        ("counting", SensorKind::Tof, ""),
        ("counting", SensorKind::Clean, ""),
        ("two-users", SensorKind::Kinect, ""),
        ("counting", SensorKind::Tof, "/blended"),
        ("counting", SensorKind::Kinect, "/blended-measured"),
    ];
    for (name, kind, look) in cases {
        let mut sensor = SensorModel::new(kind);
        let mut script = builtin(name, &sensor).expect("builtin");
        if !look.is_empty() {
            script.scene.blend_mm = 8.0;
        }
        if look.ends_with("measured") {
            sensor.profile = Profile::Measured;
        }
        let mut s = Synth::new(script, sensor, 1).expect("synth");
        let n = s.frames();
        let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let mut i = 0;
        g.bench_function(format!("render_frame/{name}/{}{look}", kind.name()), |b| {
            b.iter(|| {
                i = (i + 1) % n;
                black_box(s.render_frame(i, &mut d, &mut l, &mut p));
            })
        });
    }
    let pose = HandPose::default();
    let shape = HandShape::default();
    let mut geo = pose.geometry(&shape, Side::Right);
    g.bench_function("forward_kinematics", |b| b.iter(|| pose.geometry_into(black_box(&shape), Side::Right, &mut geo)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

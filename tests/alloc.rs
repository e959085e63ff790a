//! The per-frame path allocates nothing after warm-up: a counting global allocator watches
//! 1000 frames of the engine (one hand, two hands touching and crossing, four hands of two
//! users) after 200 frames of warm-up.
#![allow(unsafe_code)] // a GlobalAlloc wrapper is unsafe by definition; it only counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use touchless::depth::{DepthFrame, Intrinsics};
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;
use touchless::synth::sensor::SensorKind;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn frames(name: &str, kind: SensorKind, n: usize) -> (Vec<DepthFrame>, Intrinsics) {
    touchless::synth::sample_frames(name, kind, 9, n).expect("built-in script")
}

#[test]
fn no_allocation_per_frame_after_warm_up() {
    for (name, kind) in [("counting", SensorKind::Tof), ("idle", SensorKind::Tof), ("two-users", SensorKind::Kinect)] {
        let (fs, k) = frames(name, kind, 100);
        // The whole path: engine, user pairing and the gesture layer.
        let mut pipe = Pipeline::new(EngineConfig::default());
        let mut t = 0.0;
        // Warm-up: two passes over the frames, so every buffer meets its largest frame.
        for f in fs.iter().chain(fs.iter()) {
            pipe.process(f, &k, t);
            t += 33.3;
        }
        let probe = ALLOCS.load(Ordering::Relaxed);
        drop(std::hint::black_box(vec![0u8; 64]));
        assert!(ALLOCS.load(Ordering::Relaxed) > probe, "the counting allocator is in use");
        let before = ALLOCS.load(Ordering::Relaxed);
        let mut hands = 0;
        for i in 0..1000 {
            pipe.process(&fs[i % fs.len()], &k, t);
            hands += pipe.tracked.hands().len();
            t += 33.3;
        }
        let after = ALLOCS.load(Ordering::Relaxed);
        assert!(hands > 500, "{name}: the engine tracked hands ({hands})");
        assert_eq!(after - before, 0, "{name}: {} allocations in 1000 frames after warm-up", after - before);
    }
}

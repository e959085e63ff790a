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

/// The tests count the process's allocations: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn frames(name: &str, kind: SensorKind, n: usize) -> (Vec<DepthFrame>, Intrinsics) {
    touchless::synth::sample_frames(name, kind, 9, n).expect("built-in script")
}

#[test]
fn no_allocation_per_frame_after_warm_up() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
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

/// Hands far from the sensor are segmented on a finer lattice
/// (`segment.fine_lattice_mm`): the first switch to it, long after warm-up, and every
/// switch back and forth after, allocate nothing in the segmentation and the fingertip
/// stage (their buffers are sized for the finer lattice up front). (The stages alone: the
/// tracker's first sight of four hands would allocate their tracks, lattice or not.)
#[test]
fn switching_to_the_fine_lattice_allocates_nothing() {
    use touchless::engine::MAX_OBSERVATIONS;
    use touchless::fingertips::{Detector, HandObservation};
    use touchless::segment::{Segmentation, Segmenter};
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (near, k) = frames("counting", SensorKind::Tof, 100);
    // Two users standing back from the time-of-flight camera: hands at about 70 cm.
    let (far, k2) = frames("two-users", SensorKind::Tof, 100);
    assert_eq!((k.fx, k.fy, k.cx, k.cy), (k2.fx, k2.fy, k2.cx, k2.cy));
    let cfg = EngineConfig::default();
    let (mut seg, mut det) = (Segmenter::new(cfg.segment), Detector::new(cfg.fingertips));
    let mut sgm = Segmentation::default();
    let mut obs: Vec<HandObservation> = (0..MAX_OBSERVATIONS).map(|_| HandObservation::with_capacity()).collect();
    let mut run = |f: &DepthFrame, seg: &mut Segmenter, sgm: &mut Segmentation| {
        seg.run(f, &k, sgm);
        let mut n = 0;
        for b in 0..sgm.blobs.len() {
            let blob = sgm.blobs[b];
            det.run(sgm, f.depth_mm(), &k, &blob, &mut obs, &mut n);
        }
        n
    };
    for f in near.iter().chain(near.iter()) {
        run(f, &mut seg, &mut sgm);
    }
    assert_eq!(sgm.lattice, 3, "near hands: the coarse lattice");
    let before = ALLOCS.load(Ordering::Relaxed);
    let (mut fine, mut coarse, mut hands) = (0, 0, 0);
    for i in 0..1000 {
        let f = if (i / 50) % 2 == 0 { &near[i % near.len()] } else { &far[i % far.len()] };
        hands += run(f, &mut seg, &mut sgm);
        match sgm.lattice {
            2 => fine += 1,
            _ => coarse += 1,
        }
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    assert!(fine > 300 && coarse > 300 && hands > 2000, "frames on the fine / coarse lattice: {fine} / {coarse}; hands {hands}");
    assert_eq!(after - before, 0, "{} allocations in 1000 frames switching lattices", after - before);
}

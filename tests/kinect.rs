//! Kinect v1 end to end without hardware, through libfreenect's own replay mode: rendered
//! Kinect frames are written as a fakenect recording, the `fakenect:DIR` source reads them
//! back through libfreenect's fakenect library, and the frames must arrive intact (exactly
//! the depth the 11-bit disparity can carry) and the tracker must find the hands.
//! Needs Debian's libfreenect0.5 (`.ci/run` installs it); without it the test is ignored
//! (build.rs), and under CI it runs and fails.

use touchless::depth::DepthFrame;
use touchless::engine::{Engine, EngineConfig};
use touchless::source;
use touchless::source::fakenect::FakenectWriter;
use touchless::source::kinect::{kinect_mm_to_raw, kinect_raw_to_mm};
use touchless::synth::sensor::SensorKind;
use touchless::track::TrackedFrame;

const FAKENECT: &str = "/usr/lib/x86_64-linux-gnu/fakenect/libfreenect.so.0.5";

#[test]
#[cfg_attr(not(touchless_fakenect), ignore = "needs libfreenect0.5 (apt-get install libfreenect0.5)")]
fn fakenect_replay_delivers_the_frames_and_the_tracker_finds_hands() {
    assert!(std::path::Path::new(FAKENECT).exists(), "libfreenect's fakenect is missing: apt-get install libfreenect0.5");
    let (frames, _) = touchless::synth::sample_frames("two-hands", SensorKind::Kinect, 5, 24).expect("frames");
    let dir = tempfile::tempdir().expect("tmp");
    let mut w = FakenectWriter::create(dir.path()).expect("writer");
    for (i, f) in frames.iter().enumerate() {
        w.push_mm(&f.raw, 1000.0 + i as f64 / 30.0).expect("write");
    }
    drop(w);
    let spec = format!("fakenect:{}", dir.path().display());
    let mut src = source::open(&spec, false).expect("the fakenect source opens");
    assert_eq!((src.info().width, src.info().height), (640, 480));
    let mut f = DepthFrame::new(640, 480, 1.0);
    let mut engine = Engine::new(EngineConfig::default());
    let mut out = TrackedFrame::default();
    let mut with_hands = 0;
    for (i, want) in frames.iter().enumerate() {
        let t = src.next(&mut f).expect("a frame").expect("not ended");
        let expect: Vec<u16> = want.raw.iter().map(|&mm| kinect_raw_to_mm(kinect_mm_to_raw(mm))).collect();
        let same = f.raw.iter().zip(&expect).filter(|(a, b)| a == b).count();
        assert_eq!(same, expect.len(), "frame {i}: {} of {} pixels arrived as sent", same, expect.len());
        engine.process(&f, &src.info().intrinsics, t, &mut out);
        if out.hands().len() == 2 {
            with_hands += 1;
        }
    }
    assert!(with_hands >= 18, "the tracker found both hands in {with_hands} of 24 frames");
}

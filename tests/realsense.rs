//! RealSense end to end with a real `.bag`: rendered frames in 0.1 mm units are written by
//! librealsense's own recorder and software device (`scripts/realsense-write-bag.py`, through
//! PyPI's pyrealsense2), then read back natively (`bag:`) and through the pyrealsense2 bridge
//! (`realsense:FILE.bag`, librealsense's playback). Both must give the frames exactly, the
//! depth unit and the intrinsics, and the tracker must find the hand.
//! Needs pyrealsense2 2.55 (the last to write ROS1 bags) and numpy; `.ci/run` installs them.
//! Without them the test is ignored (build.rs), and under CI it runs and fails.

use touchless::depth::{self, DepthFrame};
use touchless::engine::{Engine, EngineConfig};
use touchless::source;
use touchless::synth::sensor::SensorKind;
use touchless::track::TrackedFrame;

fn have_pyrealsense() -> bool {
    // Output captured: a missing module's traceback is no part of a test run.
    std::process::Command::new("python3").args(["-c", "import pyrealsense2, numpy"]).output().is_ok_and(|o| o.status.success())
}

#[test]
#[cfg_attr(not(touchless_pyrealsense), ignore = "needs pyrealsense2 2.55 and numpy (pip install pyrealsense2==2.55.1.6486 numpy)")]
fn a_librealsense_bag_reads_natively_and_through_the_bridge() {
    assert!(have_pyrealsense(), "pyrealsense2 is missing: pip install pyrealsense2==2.55.1.6486 numpy");
    let (frames, k) = touchless::synth::sample_frames("counting", SensorKind::Tof, 3, 16).expect("frames");
    let (w, h) = (frames[0].width, frames[0].height);
    let dir = tempfile::tempdir().expect("tmp");
    let raw = dir.path().join("frames.raw");
    let mut bytes = Vec::new();
    for f in &frames {
        for &mm in &f.raw {
            bytes.extend_from_slice(&(mm.saturating_mul(10)).to_le_bytes()); // 0.1 mm units
        }
    }
    std::fs::write(&raw, &bytes).expect("raw");
    let bag = dir.path().join("rec.bag");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/realsense-write-bag.py");
    let args: Vec<String> = [
        raw.display().to_string(),
        w.to_string(),
        h.to_string(),
        k.fx.to_string(),
        k.fy.to_string(),
        k.cx.to_string(),
        k.cy.to_string(),
        "0.0001".into(),
        bag.display().to_string(),
    ]
    .into();
    let o = std::process::Command::new("python3").arg(script).args(&args).output().expect("python3");
    assert!(o.status.success(), "librealsense wrote no bag: {}", String::from_utf8_lossy(&o.stderr));

    // Natively.
    let mut r = depth::open(&format!("bag:{}", bag.display())).expect("the bag opens");
    let m = r.meta().clone();
    assert_eq!((m.width, m.height, m.frames as usize), (w, h, frames.len()));
    assert!((m.depth_scale_mm - 0.1).abs() < 1e-6, "depth unit {}", m.depth_scale_mm);
    assert!((m.intrinsics.fx - k.fx).abs() < 1e-3 && (m.intrinsics.cy - k.cy).abs() < 1e-3, "{:?}", m.intrinsics);
    let mut f = DepthFrame::new(w, h, 0.1);
    let mut engine = Engine::new(EngineConfig::default());
    let mut out = TrackedFrame::default();
    let mut with_hand = 0;
    for (i, want) in frames.iter().enumerate() {
        r.read_frame(i, &mut f).expect("frame");
        assert!(f.raw.iter().zip(&want.raw).all(|(&a, &b)| a == b.saturating_mul(10)), "frame {i} arrived changed");
        engine.process(&f, &m.intrinsics, r.time_ms(i), &mut out);
        with_hand += (out.hands().len() == 1) as usize;
    }
    assert!(with_hand >= 12, "the tracker found the hand in {with_hand} of 16 frames");

    // Through the bridge: librealsense plays the file back.
    let mut s = source::open(&format!("realsense:{}", bag.display()), false).expect("the bridge starts");
    assert_eq!((s.info().width, s.info().height), (w, h));
    assert!((s.info().depth_scale_mm - 0.1).abs() < 1e-4);
    let mut n = 0;
    while let Some(_t) = s.next(&mut f).expect("a frame") {
        assert!(f.raw.iter().zip(&frames[n].raw).all(|(&a, &b)| a == b.saturating_mul(10)), "bridge frame {n} arrived changed");
        n += 1;
    }
    assert_eq!(n, frames.len(), "every frame came through the bridge");
}

#[test]
fn a_broken_bag_is_a_named_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = dir.path().join("x.bag");
    std::fs::write(&p, b"#ROSBAG V2.0\n\x10\x00\x00\x00garbage").expect("w");
    let e = depth::open(p.to_str().expect("utf8")).err().expect("refused");
    assert!(e.to_string().contains("x.bag"), "{e}");
    std::fs::write(&p, b"hello").expect("w");
    assert!(depth::open(p.to_str().expect("utf8")).err().expect("refused").to_string().contains("ROS bag"));
}

//! `touchless sensors`: which depth cameras this machine can use right now.

use clap::Args;

#[derive(Debug, Args)]
pub struct SensorsArgs {}

pub fn run(_: SensorsArgs) -> anyhow::Result<()> {
    match touchless::source::freenect::probe() {
        Ok(0) => outln!("kinect      libfreenect is installed; no Kinect v1 connected"),
        Ok(n) => outln!("kinect      {n} Kinect v1 connected: --source kinect (or kinect:INDEX)"),
        Err(e) => outln!("kinect      unavailable: {e}"),
    }
    outln!("fakenect    --source fakenect:DIR replays a fakenect recording through libfreenect");
    match touchless::source::openni2::OpenNi2Source::open("openni2") {
        Ok(s) => {
            use touchless::source::Source;
            outln!(
                "openni2     a device: {}x{} at {} fps: --source openni2 (or openni2:URI, openni2:FILE.oni)",
                s.info().width,
                s.info().height,
                s.info().fps
            )
        }
        Err(e) => outln!("openni2     unavailable: {e}"),
    }
    match touchless::source::realsense::RealSenseSource::open("realsense") {
        Ok(s) => {
            use touchless::source::Source;
            outln!("realsense   {}: {}x{}: --source realsense", s.info().name, s.info().width, s.info().height)
        }
        Err(e) => outln!("realsense   unavailable: {e}"),
    }
    outln!("realsense   recordings: --source bag:FILE.bag (read natively) or realsense:FILE.bag (through librealsense)");
    outln!("kinect v2   not supported: libfreenect2 is not packaged in Debian (it would need libfreenect2 built from source and a source like the Kinect v1's)");
    outln!("synthetic   always: --source synth:NAME[:tof|kinect|clean][@FPS] (touchless synth --list)");
    Ok(())
}

//! `touchless sensors`: which depth cameras this machine can use right now.

use clap::Args;

#[derive(Debug, Args)]
pub struct SensorsArgs {}

pub fn run(_: SensorsArgs) -> anyhow::Result<()> {
    match touchless::sensors::freenect::probe() {
        Ok(0) => println!("kinect      libfreenect is installed; no Kinect v1 connected"),
        Ok(n) => println!("kinect      {n} Kinect v1 connected: --source kinect (or kinect:INDEX)"),
        Err(e) => println!("kinect      unavailable: {e}"),
    }
    println!("fakenect    --source fakenect:DIR replays a fakenect recording through libfreenect");
    match touchless::sensors::openni2::OpenNi2Source::open("openni2") {
        Ok(s) => {
            use touchless::serve::source::Source;
            println!(
                "openni2     a device: {}x{} at {} fps: --source openni2 (or openni2:URI, openni2:FILE.oni)",
                s.info().width,
                s.info().height,
                s.info().fps
            )
        }
        Err(e) => println!("openni2     unavailable: {e}"),
    }
    match touchless::sensors::realsense::RealSenseSource::open("realsense") {
        Ok(s) => {
            use touchless::serve::source::Source;
            println!("realsense   {}: {}x{}: --source realsense", s.info().name, s.info().width, s.info().height)
        }
        Err(e) => println!("realsense   unavailable: {e}"),
    }
    println!("realsense   recordings: --source bag:FILE.bag (read natively) or realsense:FILE.bag (through librealsense)");
    println!("kinect v2   not supported: libfreenect2 is not packaged in Debian (it would need libfreenect2 built from source and a source like the Kinect v1's)");
    println!("synthetic   always: --source synth:NAME[:tof|kinect|clean][@FPS] (touchless synth --list)");
    Ok(())
}

//! Tells the tests which optional sensor libraries (and the MQTT broker) this machine has, so that a test needing a
//! missing one is reported as ignored (with the package to install) rather than passing
//! without testing. Under CI (`CI` set) every such test runs: a missing library fails it.

use std::path::Path;
use std::process::Command;

const FAKENECT: &str = "/usr/lib/x86_64-linux-gnu/fakenect/libfreenect.so.0.5";
const OPENNI2: &str = "/usr/lib/x86_64-linux-gnu/libOpenNI2.so.0";
const MOSQUITTO: &str = "/usr/sbin/mosquitto";

fn main() {
    println!("cargo::rustc-check-cfg=cfg(touchless_fakenect, touchless_openni2, touchless_pyrealsense, touchless_mosquitto)");
    println!("cargo::rerun-if-env-changed=CI");
    println!("cargo::rerun-if-changed=build.rs");
    let ci = std::env::var_os("CI").is_some();
    for (cfg, path) in [("touchless_fakenect", FAKENECT), ("touchless_openni2", OPENNI2), ("touchless_mosquitto", MOSQUITTO)] {
        println!("cargo::rerun-if-changed={path}");
        if ci || Path::new(path).exists() {
            println!("cargo::rustc-cfg={cfg}");
        }
    }
    let py = Command::new("python3").args(["-c", "import pyrealsense2, numpy"]).output().is_ok_and(|o| o.status.success());
    if ci || py {
        println!("cargo::rustc-cfg=touchless_pyrealsense");
    }
}

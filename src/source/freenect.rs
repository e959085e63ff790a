//! Kinect v1 through libfreenect, loaded at run time (`libfreenect.so.0.5`, Debian's
//! `libfreenect0.5`; `libfreenect-dev` for headers is not needed). `fakenect:DIR` loads
//! libfreenect's replay library instead (`.../fakenect/libfreenect.so.0.5`) with
//! `FAKENECT_PATH=DIR`: the same API, fed from a recording.
//!
//! Depth comes as 11-bit disparity at 640x480 and 30 fps (`FREENECT_DEPTH_11BIT`) and is
//! converted to millimetres with the OpenKinect calibration ([`super::kinect::kinect_raw_to_mm`]);
//! the intrinsics come from the device's registration data (`freenect_camera_to_world`), or
//! are the Kinect v1 depth camera's nominal ones where that is missing (fakenect). One Kinect per process:
//! libfreenect's callback carries no user data we could use without global state.
//!
//! This is the only module with `unsafe`: the foreign calls, each commented.
#![allow(unsafe_code)]

use std::ffi::{c_int, c_void};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use libloading::{Library, Symbol};

use super::{Source, SourceError, SourceInfo};
use crate::depth::{DepthFrame, Intrinsics};

/// libfreenect's `freenect_frame_mode`, passed by value.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
struct FrameMode {
    reserved: u32,
    resolution: c_int,
    format: i32,
    bytes: i32,
    width: i16,
    height: i16,
    data_bits_per_pixel: i8,
    padding_bits_per_pixel: i8,
    framerate: i8,
    is_valid: i8,
}

const RESOLUTION_MEDIUM: c_int = 1;
const DEPTH_11BIT: c_int = 0;
const DEVICE_CAMERA: c_int = 2;

type DepthCb = extern "C" fn(dev: *mut c_void, depth: *mut c_void, timestamp: u32);

/// The latest frame the callback delivered (raw disparity) and its timestamp.
static LATEST: Mutex<Option<(Vec<u16>, u32, bool)>> = Mutex::new(None);

extern "C" fn on_depth(_dev: *mut c_void, depth: *mut c_void, timestamp: u32) {
    if depth.is_null() {
        return;
    }
    // SAFETY: in FREENECT_DEPTH_11BIT mode libfreenect (and fakenect) hand the callback a
    // buffer of 640x480 u16 values, valid for the duration of the call. fakenect's may be
    // unaligned (it points just past the PGM header), so it is read as bytes.
    let bytes = unsafe { std::slice::from_raw_parts(depth as *const u8, 640 * 480 * 2) };
    if let Ok(mut l) = LATEST.lock() {
        let (buf, ts, fresh) = l.get_or_insert_with(|| (vec![0u16; 640 * 480], 0, false));
        for (o, b) in buf.iter_mut().zip(bytes.chunks_exact(2)) {
            *o = u16::from_ne_bytes([b[0], b[1]]);
        }
        *ts = timestamp;
        *fresh = true;
    }
}

pub struct FreenectSource {
    info: SourceInfo,
    lib: Library,
    ctx: *mut c_void,
    dev: *mut c_void,
    frames: u64,
    spec: String,
    lib_path: String,
    index: c_int,
}

// SAFETY: the context and device pointers are only used from the thread that owns the source
// (the engine thread it is moved to); libfreenect allows a context to be driven from any one
// thread at a time.
unsafe impl Send for FreenectSource {}

fn err(spec: &str, message: impl Into<String>) -> SourceError {
    SourceError::Open { spec: spec.into(), message: message.into() }
}

impl FreenectSource {
    /// `kinect[:INDEX]` opens the device; `fakenect:DIR` replays a recording through
    /// libfreenect's fakenect library.
    pub fn open(spec: &str) -> Result<Self, SourceError> {
        let (lib_path, index) = if let Some(dir) = spec.strip_prefix("fakenect:") {
            if !std::path::Path::new(dir).join("INDEX.txt").exists() {
                return Err(err(spec, format!("{dir}/INDEX.txt not found: not a fakenect recording")));
            }
            // fakenect reads its recording's folder from the environment at freenect_init.
            std::env::set_var("FAKENECT_PATH", dir);
            let candidates = [
                "/usr/lib/x86_64-linux-gnu/fakenect/libfreenect.so.0.5",
                "/usr/lib/aarch64-linux-gnu/fakenect/libfreenect.so.0.5",
                "/usr/local/lib/fakenect/libfreenect.so",
            ];
            let p = candidates
                .iter()
                .find(|p| std::path::Path::new(p).exists())
                .ok_or_else(|| err(spec, "fakenect is not installed (Debian: apt-get install libfreenect0.5)"))?;
            (p.to_string(), 0)
        } else {
            let index = spec
                .strip_prefix("kinect")
                .map(|r| r.trim_start_matches(':'))
                .filter(|r| !r.is_empty())
                .map_or(Ok(0), |r| r.parse::<c_int>().map_err(|_| err(spec, "the device index must be a number")))?;
            ("libfreenect.so.0.5".to_string(), index)
        };
        let mut s = FreenectSource {
            info: SourceInfo {
                name: spec.into(),
                width: 640,
                height: 480,
                fps: 30.0,
                intrinsics: Intrinsics::KINECT_640X480,
                depth_scale_mm: 1.0,
                // A Kinect v1 ([`crate::depth::range::KNOWN`]).
                min_range_mm: crate::depth::range::known_min_range_mm("kinect v1"),
            },
            // SAFETY: loading libfreenect runs its (side-effect free) initialisers only.
            lib: unsafe { Library::new(&lib_path) }.map_err(|e| {
                err(spec, format!("cannot load {lib_path} ({e}); install libfreenect (Debian: apt-get install libfreenect0.5)"))
            })?,
            ctx: std::ptr::null_mut(),
            dev: std::ptr::null_mut(),
            frames: 0,
            spec: spec.into(),
            lib_path,
            index,
        };
        s.start()?;
        Ok(s)
    }

    fn sym<T>(&self, name: &[u8]) -> Result<Symbol<'_, T>, SourceError> {
        // SAFETY: each symbol is declared below with libfreenect's C signature (libfreenect.h, 0.5).
        unsafe { self.lib.get(name) }
            .map_err(|e| err(&self.spec, format!("{}: missing {} ({e})", self.lib_path, String::from_utf8_lossy(name))))
    }

    fn start(&mut self) -> Result<(), SourceError> {
        type Init = unsafe extern "C" fn(*mut *mut c_void, *mut c_void) -> c_int;
        type Num = unsafe extern "C" fn(*mut c_void) -> c_int;
        type Sub = unsafe extern "C" fn(*mut c_void, c_int);
        type OpenDev = unsafe extern "C" fn(*mut c_void, *mut *mut c_void, c_int) -> c_int;
        type Find = unsafe extern "C" fn(c_int, c_int) -> FrameMode;
        type SetMode = unsafe extern "C" fn(*mut c_void, FrameMode) -> c_int;
        type SetCb = unsafe extern "C" fn(*mut c_void, DepthCb);
        type Start = unsafe extern "C" fn(*mut c_void) -> c_int;
        let mut ctx = std::ptr::null_mut();
        // SAFETY: the calls follow libfreenect's documented sequence; every pointer passed is
        // either ours (out-parameters) or one libfreenect returned.
        unsafe {
            if (self.sym::<Init>(b"freenect_init\0")?)(&mut ctx, std::ptr::null_mut()) < 0 || ctx.is_null() {
                return Err(err(&self.spec, "freenect_init failed (is the USB device accessible?)"));
            }
            self.ctx = ctx;
            (self.sym::<Sub>(b"freenect_select_subdevices\0")?)(ctx, DEVICE_CAMERA);
            let n = (self.sym::<Num>(b"freenect_num_devices\0")?)(ctx);
            if n <= self.index {
                return Err(err(&self.spec, format!("no Kinect found (libfreenect sees {n} device(s))")));
            }
            let mut dev = std::ptr::null_mut();
            if (self.sym::<OpenDev>(b"freenect_open_device\0")?)(ctx, &mut dev, self.index) < 0 || dev.is_null() {
                return Err(err(&self.spec, format!("cannot open Kinect {}", self.index)));
            }
            self.dev = dev;
            let mode = (self.sym::<Find>(b"freenect_find_depth_mode\0")?)(RESOLUTION_MEDIUM, DEPTH_11BIT);
            if mode.is_valid == 0 || mode.width != 640 || mode.height != 480 {
                return Err(err(&self.spec, "the device has no 640x480 11-bit depth mode"));
            }
            if (self.sym::<SetMode>(b"freenect_set_depth_mode\0")?)(dev, mode) < 0 {
                return Err(err(&self.spec, "freenect_set_depth_mode failed"));
            }
            (self.sym::<SetCb>(b"freenect_set_depth_callback\0")?)(dev, on_depth);
            // The device's own calibration: libfreenect maps image to world with the zero
            // plane the Kinect reports; the focal length follows from a point 100 px off
            // centre at 1 m. fakenect has no such call: the nominal intrinsics stay.
            type ToWorld = unsafe extern "C" fn(*mut c_void, c_int, c_int, c_int, *mut f64, *mut f64);
            if let Ok(to_world) = self.sym::<ToWorld>(b"freenect_camera_to_world\0") {
                let (mut wx, mut wy) = (0.0, 0.0);
                to_world(dev, 420, 340, 1000, &mut wx, &mut wy);
                if wx > 1.0 && wy > 1.0 {
                    self.info.intrinsics = Intrinsics { fx: 100.0 * 1000.0 / wx, fy: 100.0 * 1000.0 / wy, cx: 320.0, cy: 240.0 };
                }
            }
            if (self.sym::<Start>(b"freenect_start_depth\0")?)(dev) < 0 {
                return Err(err(&self.spec, "freenect_start_depth failed"));
            }
        }
        Ok(())
    }

    fn stop(&mut self) {
        type Dev = unsafe extern "C" fn(*mut c_void) -> c_int;
        // SAFETY: the pointers came from freenect_open_device / freenect_init and are cleared.
        unsafe {
            if !self.dev.is_null() {
                if let Ok(f) = self.sym::<Dev>(b"freenect_stop_depth\0") {
                    f(self.dev);
                }
                if let Ok(f) = self.sym::<Dev>(b"freenect_close_device\0") {
                    f(self.dev);
                }
            }
            if !self.ctx.is_null() {
                if let Ok(f) = self.sym::<Dev>(b"freenect_shutdown\0") {
                    f(self.ctx);
                }
            }
        }
        self.dev = std::ptr::null_mut();
        self.ctx = std::ptr::null_mut();
    }
}

impl Drop for FreenectSource {
    fn drop(&mut self) {
        self.stop();
    }
}

impl Source for FreenectSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        type Process = unsafe extern "C" fn(*mut c_void) -> c_int;
        if self.ctx.is_null() {
            return Err(err(&self.spec, "the device is closed"));
        }
        let process = self.sym::<Process>(b"freenect_process_events\0")?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            // SAFETY: ctx is the live context from freenect_init.
            if unsafe { process(self.ctx) } < 0 {
                return Err(SourceError::Frame {
                    spec: self.spec.clone(),
                    frame: self.frames as usize,
                    message: "freenect_process_events failed (device unplugged?)".into(),
                });
            }
            if let Ok(mut l) = LATEST.lock() {
                if let Some((buf, _ts, fresh)) = l.as_mut() {
                    if *fresh {
                        *fresh = false;
                        out.reset(640, 480, 1.0);
                        for (o, &r) in out.raw.iter_mut().zip(buf.iter()) {
                            *o = super::kinect::kinect_raw_to_mm(r);
                        }
                        // Frame times at the depth stream's 30 fps (the device timestamp is a
                        // free-running counter that fakenect replays as recorded).
                        let t = self.frames as f64 * 1000.0 / 30.0;
                        self.frames += 1;
                        return Ok(Some(t));
                    }
                }
            }
            if Instant::now() > deadline {
                return Err(SourceError::Frame {
                    spec: self.spec.clone(),
                    frame: self.frames as usize,
                    message: "no depth frame for 2 s".into(),
                });
            }
        }
    }

    fn reopen(&mut self) -> Result<(), SourceError> {
        self.stop();
        self.start()
    }

    fn paced(&self) -> bool {
        // libfreenect delivers at the device's rate (fakenect replays at the recorded rate).
        false
    }
}

/// How many Kinects libfreenect sees, or why it cannot tell.
pub fn probe() -> Result<i32, String> {
    type Init = unsafe extern "C" fn(*mut *mut c_void, *mut c_void) -> c_int;
    type Num = unsafe extern "C" fn(*mut c_void) -> c_int;
    type Shutdown = unsafe extern "C" fn(*mut c_void) -> c_int;
    // SAFETY: as in `FreenectSource::start`: libfreenect's C API with its documented signatures.
    unsafe {
        let lib = Library::new("libfreenect.so.0.5")
            .map_err(|e| format!("libfreenect not installed ({e}); Debian: apt-get install libfreenect0.5"))?;
        let init: Symbol<Init> = lib.get(b"freenect_init\0").map_err(|e| e.to_string())?;
        let num: Symbol<Num> = lib.get(b"freenect_num_devices\0").map_err(|e| e.to_string())?;
        let shutdown: Symbol<Shutdown> = lib.get(b"freenect_shutdown\0").map_err(|e| e.to_string())?;
        let mut ctx = std::ptr::null_mut();
        if init(&mut ctx, std::ptr::null_mut()) < 0 || ctx.is_null() {
            return Err("freenect_init failed (USB not accessible?)".into());
        }
        let n = num(ctx);
        shutdown(ctx);
        Ok(n)
    }
}

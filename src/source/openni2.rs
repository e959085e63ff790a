//! OpenNI2 cameras (Asus Xtion, PrimeSense, many Orbbec) through OpenNI2's C API, loaded at
//! run time (`libOpenNI2.so.0`, Debian's `libopenni2-0`). `openni2` opens the first device,
//! `openni2:URI` a given one; OpenNI2's file driver takes an `.oni` recording's path as the
//! URI, so `openni2:/path/rec.oni` plays it back. Depth in 1 mm or 100 µm units is converted
//! to millimetres, a mirrored stream is un-mirrored, and the intrinsics come from the
//! stream's fields of view.
#![allow(unsafe_code)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};

use libloading::{Library, Symbol};

use super::{Source, SourceError, SourceInfo};
use crate::depth::{DepthFrame, Intrinsics};

const API_VERSION: c_int = 2 * 1000 + 2;
const SENSOR_DEPTH: c_int = 3;
pub const PIXEL_DEPTH_1_MM: c_int = 100;
pub const PIXEL_DEPTH_100_UM: c_int = 101;
const PROP_HFOV: c_int = 1;
const PROP_VFOV: c_int = 2;
const PROP_VIDEO_MODE: c_int = 3;
const PROP_MIRRORING: c_int = 7;

#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
struct VideoMode {
    pixel_format: c_int,
    resolution_x: c_int,
    resolution_y: c_int,
    fps: c_int,
}

#[repr(C)]
struct OniFrame {
    data_size: c_int,
    data: *mut c_void,
    sensor_type: c_int,
    timestamp: u64,
    frame_index: c_int,
    width: c_int,
    height: c_int,
    video_mode: VideoMode,
    cropping_enabled: c_int,
    crop_origin_x: c_int,
    crop_origin_y: c_int,
    stride: c_int,
}

#[repr(C)]
struct DeviceInfo {
    uri: [c_char; 256],
    vendor: [c_char; 256],
    name: [c_char; 256],
    usb_vendor_id: u16,
    usb_product_id: u16,
}

/// Convert one OpenNI2 depth buffer (`stride` bytes per row, little-endian u16) into
/// millimetres; `mirrored` streams are flipped back so that image x grows to the camera's
/// right. Errors name what does not fit.
pub fn convert_depth(
    format: c_int,
    data: &[u8],
    stride: usize,
    width: u32,
    height: u32,
    mirrored: bool,
    out: &mut DepthFrame,
) -> Result<(), String> {
    let (w, h) = (width as usize, height as usize);
    if stride < 2 * w || data.len() < stride * h.saturating_sub(1) + 2 * w {
        return Err(format!("a {width}x{height} depth frame with stride {stride} needs {} bytes, got {}", stride * h, data.len()));
    }
    let scale = match format {
        PIXEL_DEPTH_1_MM => 1.0f32,
        PIXEL_DEPTH_100_UM => 0.1,
        f => return Err(format!("pixel format {f} is not a depth format touchless reads (1 mm or 100 µm)")),
    };
    out.reset(width, height, 1.0);
    for y in 0..h {
        let row = &data[y * stride..y * stride + 2 * w];
        for x in 0..w {
            let v = u16::from_le_bytes([row[2 * x], row[2 * x + 1]]);
            let ox = if mirrored { w - 1 - x } else { x };
            out.raw[y * w + ox] = (v as f32 * scale).round().min(u16::MAX as f32) as u16;
        }
    }
    Ok(())
}

/// Pinhole intrinsics from the fields of view (radians) and the resolution.
pub fn intrinsics_from_fov(width: u32, height: u32, hfov: f32, vfov: f32) -> Intrinsics {
    let fx = width as f64 / 2.0 / (hfov as f64 / 2.0).tan();
    let fy = height as f64 / 2.0 / (vfov as f64 / 2.0).tan();
    Intrinsics { fx, fy, cx: width as f64 / 2.0, cy: height as f64 / 2.0 }
}

pub struct OpenNi2Source {
    info: SourceInfo,
    lib: Library,
    dev: *mut c_void,
    stream: *mut c_void,
    mirrored: bool,
    frames: u64,
    spec: String,
    t0: Option<u64>,
}

// SAFETY: the handles are used only by the thread that owns the source.
unsafe impl Send for OpenNi2Source {}

fn err(spec: &str, message: impl Into<String>) -> SourceError {
    SourceError::Open { spec: spec.into(), message: message.into() }
}

impl OpenNi2Source {
    pub fn open(spec: &str) -> Result<Self, SourceError> {
        let uri = spec.strip_prefix("openni2").map(|r| r.trim_start_matches(':')).filter(|r| !r.is_empty()).map(str::to_string);
        // SAFETY: loading the library runs OpenNI2's initialisers only.
        let lib = unsafe { Library::new("libOpenNI2.so.0") }
            .map_err(|e| err(spec, format!("cannot load libOpenNI2.so.0 ({e}); Debian: apt-get install libopenni2-0")))?;
        let mut s = OpenNi2Source {
            info: SourceInfo {
                name: spec.into(),
                width: 0,
                height: 0,
                fps: 30.0,
                intrinsics: Intrinsics::KINECT_640X480,
                depth_scale_mm: 1.0,
                min_range_mm: None,
            },
            lib,
            dev: std::ptr::null_mut(),
            stream: std::ptr::null_mut(),
            mirrored: false,
            frames: 0,
            spec: spec.into(),
            t0: None,
        };
        s.start(uri)?;
        Ok(s)
    }

    fn sym<T>(&self, name: &[u8]) -> Result<Symbol<'_, T>, SourceError> {
        // SAFETY: each symbol is declared with OpenNI2's C signature (OniCAPI.h, API 2.2).
        unsafe { self.lib.get(name) }.map_err(|e| err(&self.spec, format!("libOpenNI2: missing {} ({e})", String::from_utf8_lossy(name))))
    }

    fn last_error(&self) -> String {
        type ExtErr = unsafe extern "C" fn() -> *const c_char;
        match self.sym::<ExtErr>(b"oniGetExtendedError\0") {
            // SAFETY: OpenNI2 returns a NUL-terminated static string (possibly empty).
            Ok(f) => unsafe {
                let p = f();
                if p.is_null() {
                    String::new()
                } else {
                    CStr::from_ptr(p).to_string_lossy().into_owned()
                }
            },
            Err(_) => String::new(),
        }
    }

    fn start(&mut self, uri: Option<String>) -> Result<(), SourceError> {
        type Init = unsafe extern "C" fn(c_int) -> c_int;
        type List = unsafe extern "C" fn(*mut *mut DeviceInfo, *mut c_int) -> c_int;
        type Release = unsafe extern "C" fn(*mut DeviceInfo) -> c_int;
        type Open = unsafe extern "C" fn(*const c_char, *mut *mut c_void) -> c_int;
        type Create = unsafe extern "C" fn(*mut c_void, c_int, *mut *mut c_void) -> c_int;
        type Start = unsafe extern "C" fn(*mut c_void) -> c_int;
        type GetProp = unsafe extern "C" fn(*mut c_void, c_int, *mut c_void, *mut c_int) -> c_int;
        // SAFETY: OpenNI2's documented call sequence; out-parameters are ours, handles theirs.
        unsafe {
            if (self.sym::<Init>(b"oniInitialize\0")?)(API_VERSION) != 0 {
                return Err(err(&self.spec, format!("oniInitialize failed: {}", self.last_error())));
            }
            let uri = match uri {
                Some(u) => u,
                None => {
                    let (mut list, mut n) = (std::ptr::null_mut(), 0);
                    if (self.sym::<List>(b"oniGetDeviceList\0")?)(&mut list, &mut n) != 0 {
                        return Err(err(&self.spec, format!("oniGetDeviceList failed: {}", self.last_error())));
                    }
                    let first = if n > 0 && !list.is_null() {
                        Some(CStr::from_ptr((*list).uri.as_ptr()).to_string_lossy().into_owned())
                    } else {
                        None
                    };
                    (self.sym::<Release>(b"oniReleaseDeviceList\0")?)(list);
                    first.ok_or_else(|| err(&self.spec, "no OpenNI2 device found (OpenNI2 sees 0 devices: is one plugged in?)"))?
                }
            };
            let c_uri = CString::new(uri.clone()).map_err(|_| err(&self.spec, "the URI contains a NUL byte"))?;
            let mut dev = std::ptr::null_mut();
            if (self.sym::<Open>(b"oniDeviceOpen\0")?)(c_uri.as_ptr(), &mut dev) != 0 || dev.is_null() {
                return Err(err(&self.spec, format!("cannot open OpenNI2 device {uri:?}: {}", self.last_error())));
            }
            self.dev = dev;
            let mut stream = std::ptr::null_mut();
            if (self.sym::<Create>(b"oniDeviceCreateStream\0")?)(dev, SENSOR_DEPTH, &mut stream) != 0 || stream.is_null() {
                return Err(err(&self.spec, format!("the device has no depth stream: {}", self.last_error())));
            }
            self.stream = stream;
            let get = self.sym::<GetProp>(b"oniStreamGetProperty\0")?;
            let mut mode = VideoMode::default();
            let mut size = std::mem::size_of::<VideoMode>() as c_int;
            get(stream, PROP_VIDEO_MODE, &mut mode as *mut VideoMode as *mut c_void, &mut size);
            let (mut hfov, mut vfov) = (1.0225f32, 0.7946f32); // PrimeSense defaults (58.6°, 45.5°)
            let mut fs = std::mem::size_of::<f32>() as c_int;
            get(stream, PROP_HFOV, &mut hfov as *mut f32 as *mut c_void, &mut fs);
            get(stream, PROP_VFOV, &mut vfov as *mut f32 as *mut c_void, &mut fs);
            let mut mirror: c_int = 0;
            let mut ms = std::mem::size_of::<c_int>() as c_int;
            get(stream, PROP_MIRRORING, &mut mirror as *mut c_int as *mut c_void, &mut ms);
            self.mirrored = mirror != 0;
            if (self.sym::<Start>(b"oniStreamStart\0")?)(stream) != 0 {
                return Err(err(&self.spec, format!("oniStreamStart failed: {}", self.last_error())));
            }
            let (w, h) = (mode.resolution_x.max(1) as u32, mode.resolution_y.max(1) as u32);
            self.info.width = w;
            self.info.height = h;
            self.info.fps = if mode.fps > 0 { mode.fps as f64 } else { 30.0 };
            self.info.intrinsics = intrinsics_from_fov(w, h, hfov, vfov);
        }
        Ok(())
    }

    fn stop(&mut self) {
        type Destroy = unsafe extern "C" fn(*mut c_void);
        type Close = unsafe extern "C" fn(*mut c_void) -> c_int;
        type Shutdown = unsafe extern "C" fn();
        // SAFETY: the handles came from OpenNI2 and are cleared after release.
        unsafe {
            if !self.stream.is_null() {
                if let Ok(f) = self.sym::<Destroy>(b"oniStreamDestroy\0") {
                    f(self.stream);
                }
            }
            if !self.dev.is_null() {
                if let Ok(f) = self.sym::<Close>(b"oniDeviceClose\0") {
                    f(self.dev);
                }
            }
            if let Ok(f) = self.sym::<Shutdown>(b"oniShutdown\0") {
                f();
            }
        }
        self.stream = std::ptr::null_mut();
        self.dev = std::ptr::null_mut();
    }
}

impl Drop for OpenNi2Source {
    fn drop(&mut self) {
        self.stop();
    }
}

impl Source for OpenNi2Source {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        type Read = unsafe extern "C" fn(*mut c_void, *mut *mut OniFrame) -> c_int;
        type Release = unsafe extern "C" fn(*mut OniFrame);
        if self.stream.is_null() {
            return Err(err(&self.spec, "the stream is closed"));
        }
        let mut f = std::ptr::null_mut();
        // SAFETY: the stream handle is live; the frame is released below after copying.
        unsafe {
            if (self.sym::<Read>(b"oniStreamReadFrame\0")?)(self.stream, &mut f) != 0 || f.is_null() {
                return Err(SourceError::Frame {
                    spec: self.spec.clone(),
                    frame: self.frames as usize,
                    message: format!("oniStreamReadFrame failed: {}", self.last_error()),
                });
            }
            let fr = &*f;
            let data = std::slice::from_raw_parts(fr.data as *const u8, fr.data_size.max(0) as usize);
            let r = convert_depth(
                fr.video_mode.pixel_format,
                data,
                fr.stride.max(0) as usize,
                fr.width.max(0) as u32,
                fr.height.max(0) as u32,
                self.mirrored,
                out,
            );
            let ts = fr.timestamp;
            (self.sym::<Release>(b"oniFrameRelease\0")?)(f);
            r.map_err(|message| SourceError::Frame { spec: self.spec.clone(), frame: self.frames as usize, message })?;
            let t0 = *self.t0.get_or_insert(ts);
            self.frames += 1;
            // OpenNI2 timestamps are microseconds.
            Ok(Some(ts.saturating_sub(t0) as f64 / 1000.0))
        }
    }

    fn reopen(&mut self) -> Result<(), SourceError> {
        self.stop();
        self.start(self.spec.strip_prefix("openni2").map(|r| r.trim_start_matches(':')).filter(|r| !r.is_empty()).map(str::to_string))
    }

    fn paced(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn buffer(w: usize, h: usize, stride: usize, f: impl Fn(usize, usize) -> u16) -> Vec<u8> {
        let mut b = vec![0xAAu8; stride * h];
        for y in 0..h {
            for x in 0..w {
                b[y * stride + 2 * x..y * stride + 2 * x + 2].copy_from_slice(&f(x, y).to_le_bytes());
            }
        }
        b
    }

    #[test]
    fn converts_1mm_and_100um_with_padding_and_mirroring() {
        let (w, h) = (4usize, 3usize);
        let mut out = DepthFrame::new(1, 1, 1.0);
        // 1 mm units, rows padded to 12 bytes.
        let b = buffer(w, h, 12, |x, y| (1000 + 10 * x + 100 * y) as u16);
        convert_depth(PIXEL_DEPTH_1_MM, &b, 12, 4, 3, false, &mut out).expect("ok");
        assert_eq!(out.raw[0], 1000);
        assert_eq!(out.raw[w * 2 + 3], 1230);
        // 100 µm units: 12345 → 1234.5 mm → 1235 (rounded).
        let b = buffer(w, h, 8, |_, _| 12345);
        convert_depth(PIXEL_DEPTH_100_UM, &b, 8, 4, 3, false, &mut out).expect("ok");
        assert!(out.raw.iter().all(|&v| v == 1235), "{:?}", out.raw);
        // Mirrored: the first column lands last.
        let b = buffer(w, h, 8, |x, _| if x == 0 { 500 } else { 0 });
        convert_depth(PIXEL_DEPTH_1_MM, &b, 8, 4, 3, true, &mut out).expect("ok");
        assert_eq!((out.raw[0], out.raw[3]), (0, 500));
    }

    #[test]
    fn refuses_what_does_not_fit() {
        let mut out = DepthFrame::new(1, 1, 1.0);
        assert!(convert_depth(PIXEL_DEPTH_1_MM, &[0u8; 10], 8, 4, 3, false, &mut out).expect_err("short").contains("needs"));
        assert!(convert_depth(200, &[0u8; 24], 8, 4, 3, false, &mut out).expect_err("rgb").contains("pixel format 200"));
    }

    #[test]
    fn intrinsics_from_the_fields_of_view() {
        let k = intrinsics_from_fov(640, 480, 1.0225, 0.7946);
        assert!((k.fx - 570.0).abs() < 5.0 && (k.fy - 570.0).abs() < 5.0, "{k:?}");
    }
}

//! Write a recording in fakenect's format (libfreenect's `fakenect-record`): a folder with
//! `INDEX.txt` listing one file per line, depth frames as `d-<seconds>-<timestamp>.pgm`, each
//! a one-line PGM header (`P5 640 480 65535`) followed by the raw 11-bit disparity buffer in
//! the machine's byte order, exactly what libfreenect's depth callback delivers.

use std::fs;
use std::io::Write;
use std::path::Path;

use super::kinect::kinect_mm_to_raw;

pub struct FakenectWriter {
    dir: std::path::PathBuf,
    index: fs::File,
    n: u32,
    buf: Vec<u8>,
}

impl FakenectWriter {
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        fs::create_dir_all(dir)?;
        let index = fs::File::create(dir.join("INDEX.txt"))?;
        Ok(FakenectWriter { dir: dir.to_path_buf(), index, n: 0, buf: Vec::new() })
    }

    /// Append a 640x480 depth frame in millimetres taken at `t_s` seconds.
    pub fn push_mm(&mut self, depth_mm: &[u16], t_s: f64) -> std::io::Result<()> {
        if depth_mm.len() != 640 * 480 {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("a Kinect frame is 640x480, not {} pixels", depth_mm.len()),
            ));
        }
        let name = format!("d-{t_s:.6}-{:08}.pgm", self.n.wrapping_mul(1_000_000));
        self.buf.clear();
        self.buf.extend_from_slice(b"P5 640 480 65535\n");
        for &mm in depth_mm {
            self.buf.extend_from_slice(&kinect_mm_to_raw(mm).to_ne_bytes());
        }
        fs::write(self.dir.join(&name), &self.buf)?;
        writeln!(self.index, "{name}")?;
        self.index.flush()?;
        self.n += 1;
        Ok(())
    }
}

//! Errors of the sequence readers and writers. Every variant names the file it is about.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SeqError {
    /// The I/O error is in the message, not a source: a chain printed whole would give it
    /// twice.
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    #[error("{path}: line {line}: invalid JSON: {msg}")]
    Json { path: PathBuf, line: usize, msg: String },
    #[error("{path}: not a readable PNG: {msg}")]
    Png { path: PathBuf, msg: String },
    #[error("{path}: frame is {got_w}x{got_h}, the sequence says {want_w}x{want_h}")]
    WrongSize { path: PathBuf, want_w: u32, want_h: u32, got_w: u32, got_h: u32 },
    #[error("{path}: missing frame {frame} (the sequence says it has {frames} frames)")]
    MissingFrame { path: PathBuf, frame: usize, frames: usize },
    #[error("{path}: unknown format {found:?} (this reader understands \"touchless-seq/1\")")]
    UnknownFormat { path: PathBuf, found: String },
    #[error("{path}: frame {frame}: time {t_ms} ms is not after the previous frame's {prev_ms} ms")]
    NonMonotonicTime { path: PathBuf, frame: usize, prev_ms: f64, t_ms: f64 },
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
    #[error("{path}: cannot tell the format (no sequence.json, ICVL labels, MSRA .bin files or NYU depth PNGs)")]
    Undetected { path: PathBuf },
    #[error("frame {frame} is out of range (the sequence has {frames} frames)")]
    OutOfRange { frame: usize, frames: usize },
}

impl SeqError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SeqError::Io { path: path.into(), err: source }
    }
    pub(crate) fn invalid(path: impl Into<PathBuf>, msg: impl Into<String>) -> Self {
        SeqError::Invalid { path: path.into(), msg: msg.into() }
    }
}

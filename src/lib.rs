//! touchless: a depth camera as a multi-touch surface in the air.
//!
//! Modules follow the frame: [`depth`] (frames, sequences, datasets) → [`segment`] (hands
//! in front of the body) → [`fingertips`] (palm and geodesic fingertips, thesis chapter 3)
//! → [`track`] (Kalman tracks and ids), wired by [`engine`]; [`protocol`] writes the
//! tracker's output, [`eval`] scores it. [`hand`] and [`synth`] make synthetic depth with
//! exact ground truth to measure all of it.

pub mod config;
pub mod depth;
pub mod engine;
pub mod estimate;
pub mod eval;
pub mod fingertips;
pub mod forest;
pub mod hand;
pub mod pipeline;
pub mod protocol;
pub mod segment;
pub mod serve;
pub mod source;
pub mod synth;
pub mod track;

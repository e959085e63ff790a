//! touchless: a depth camera as a multi-touch surface in the air.
//!
//! Modules follow the frame: [`depth`] (frames, sequences, datasets) → [`hand`] (the
//! kinematic hand model) → [`synth`] (the renderer that makes depth with ground truth).

pub mod depth;
pub mod engine;
pub mod eval;
pub mod fingertips;
pub mod hand;
pub mod protocol;
pub mod segment;
pub mod synth;
pub mod track;

//! Readers for public hand-pose datasets, so users can replay and score on what they have:
//! ICVL (16-bit PNG + a labels text file), MSRA 2015 (`.bin` float depth + `joint.txt`),
//! NYU (RGB PNG with depth in green and blue + a CSV export of `joint_data.mat`).
//! Each maps its joints onto the spec's 21-joint order; joints a dataset does not label
//! are `null`. Dataset truth has no `extended` flags, so fingertip scoring takes every
//! labelled tip as extended and visible (these datasets label visible hands).

pub mod icvl;
pub mod msra;
pub mod nyu;
pub mod realsense_bag;

use std::fs;
use std::path::Path;

use super::{FrameTruth, HandTruth, SeqError};

/// Which reader fits what is at `path`.
pub fn detect(path: &Path) -> Result<&'static str, SeqError> {
    if path.is_file() {
        return match path.extension().and_then(|e| e.to_str()) {
            Some("txt") => Ok("icvl"),
            Some("bag") => Ok("bag"),
            Some("json") if path.file_name().is_some_and(|n| n == "sequence.json") => {
                Err(SeqError::invalid(path, "give the sequence's folder, not its sequence.json"))
            }
            _ => Err(SeqError::Undetected { path: path.into() }),
        };
    }
    if path.join("sequence.json").is_file() {
        return Ok("seq");
    }
    let names = list_dir(path)?;
    if names.iter().any(|n| n.ends_with("_depth.bin")) {
        return Ok("msra");
    }
    if names.iter().any(|n| n.starts_with("depth_") && n.ends_with(".png")) {
        return Ok("nyu");
    }
    if names.iter().any(|n| n.ends_with(".txt")) {
        return Ok("icvl");
    }
    Err(SeqError::Undetected { path: path.into() })
}

pub(crate) fn list_dir(path: &Path) -> Result<Vec<String>, SeqError> {
    let rd = fs::read_dir(path).map_err(|e| SeqError::io(path, e))?;
    let mut names: Vec<String> = rd.filter_map(|e| e.ok()).filter_map(|e| e.file_name().into_string().ok()).collect();
    names.sort();
    Ok(names)
}

/// Truth for a dataset frame: one hand, `joints` as given, every labelled tip extended and
/// visible (the datasets label hands in view).
pub(crate) fn dataset_truth(frame: usize, t_ms: f64, joints: Vec<Option<[f64; 3]>>) -> FrameTruth {
    let tips = [4usize, 8, 12, 16, 20].map(|j| joints.get(j).copied().flatten().is_some());
    FrameTruth {
        frame: frame as u64,
        t_ms,
        hands: vec![HandTruth { id: 0, side: None, joints: Some(joints), extended: Some(tips), visible_tips: Some(tips), letter: None }],
    }
}

pub(crate) fn parse_floats(path: &Path, line_no: usize, text: &str) -> Result<Vec<f64>, SeqError> {
    text.split_whitespace()
        .map(|t| t.parse::<f64>().map_err(|_| SeqError::invalid(path, format!("line {line_no}: {t:?} is not a number"))))
        .collect()
}

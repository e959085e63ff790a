//! Sensors' minimum range: no reading comes nearer than it (a surface nearer reads 0). The
//! fingertip detector needs it to tell a hand held too close, whose nearest parts the sensor
//! drops, from fingers pointing at it ([`crate::fingertips::FingertipConfig::sensor_min_mm`]).
//!
//! A sequence's `sequence.json` may say it (`range_mm`, an optional field this project adds to
//! `touchless-seq/1`); otherwise it is looked up from the free-text `sensor` description, or
//! a live device's name, in [`KNOWN`].

/// Known sensors' minimum range (mm), matched case-insensitively as a substring of the
/// description, first match wins. Sources: `shared/reference/hand-model-facts.md`, section 5
/// (Kinect v1: near mode 0.4 m, default 0.8 m: the nearer of the two, so that no depth the
/// sensor can read is taken for too near; Kinect v2 0.5 m; SR300/SR305/F200 0.2 m; D415 0.16 m and D435 0.11 m;
/// Senz3D 0.15 m), and this project's renderer (`crate::synth::sensor`).
pub const KNOWN: &[(&str, f32)] = &[
    ("synthetic-tof", 150.0),
    ("synthetic-clean", 150.0),
    ("synthetic-kinect", 400.0),
    ("kinect v2", 500.0),
    ("kinect v1", 400.0),
    ("primesense", 400.0),
    ("sr305", 200.0),
    ("sr300", 200.0),
    ("f200", 200.0),
    ("d415", 160.0),
    ("d435", 110.0),
    ("senz3d", 150.0),
];

/// The minimum range of the sensor `description` names, if it is a known one.
pub fn known_min_range_mm(description: &str) -> Option<f32> {
    let d = description.to_ascii_lowercase();
    KNOWN.iter().find(|(name, _)| d.contains(name)).map(|&(_, mm)| mm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptions_name_their_sensors() {
        assert_eq!(known_min_range_mm("synthetic-tof (320x240 time-of-flight model)"), Some(150.0));
        assert_eq!(known_min_range_mm("synthetic-kinect (Kinect v1 structured-light model)"), Some(400.0));
        assert_eq!(known_min_range_mm("Intel RealSense SR305 (firmware 3.26)"), Some(200.0));
        assert_eq!(known_min_range_mm("realsense:0 (Intel RealSense D435)"), Some(110.0));
        assert_eq!(known_min_range_mm("NYU Hand Pose, Kinect v1 camera 1"), Some(400.0));
        assert_eq!(known_min_range_mm("ICVL (Senz3D time-of-flight)"), Some(150.0));
        assert_eq!(known_min_range_mm("realsense-bag"), None);
        assert_eq!(known_min_range_mm(""), None);
    }
}

//! Kinect v1's depth encoding: 11-bit disparity and millimetres, both ways.

/// Kinect v1's 11-bit disparity → millimetres (the OpenKinect calibration the renderer's
/// Kinect model also uses); `0` where there is no reading (2047) or no valid depth.
pub fn kinect_raw_to_mm(raw: u16) -> u16 {
    if raw >= 2047 {
        return 0;
    }
    let den = -0.003_071_101_6 * raw as f64 + 3.330_949_516_1;
    if den <= 0.0 {
        return 0;
    }
    let mm = 1000.0 / den;
    if (300.0..=10_000.0).contains(&mm) {
        mm.round() as u16
    } else {
        0
    }
}

/// Millimetres → the nearest 11-bit disparity (2047 for no depth).
pub fn kinect_mm_to_raw(mm: u16) -> u16 {
    if mm == 0 {
        return 2047;
    }
    let d = (3.330_949_516_1 - 1000.0 / mm as f64) / 0.003_071_101_6;
    if (0.0..2047.0).contains(&d) {
        d.round() as u16
    } else {
        2047
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disparity_round_trips_within_its_quantisation() {
        for mm in [500u16, 800, 1000, 1500, 2500, 4000] {
            let back = kinect_raw_to_mm(kinect_mm_to_raw(mm));
            // One disparity step at z is about z² · 0.0030711 / 1000 mm.
            let step = (mm as f64).powi(2) * 0.003_071_1 / 1000.0;
            assert!((back as f64 - mm as f64).abs() <= step, "{mm} → {back}");
        }
        assert_eq!(kinect_raw_to_mm(2047), 0);
        assert_eq!(kinect_mm_to_raw(0), 2047);
    }
}

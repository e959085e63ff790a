//! The One Euro filter (Casiez, Roussel & Vogel, CHI 2012): a low-pass filter whose cutoff
//! rises with speed, so slow motion is smoothed and fast motion keeps up.

use serde::{Deserialize, Serialize};

/// Settings (the `[track.smoothing]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OneEuroConfig {
    pub enabled: bool,
    /// Cutoff at rest (Hz): lower is smoother.
    pub min_cutoff_hz: f32,
    /// How fast the cutoff rises with speed (per mm/s).
    pub beta: f32,
    /// Cutoff for the speed estimate (Hz).
    pub d_cutoff_hz: f32,
}

impl Default for OneEuroConfig {
    fn default() -> Self {
        OneEuroConfig { enabled: false, min_cutoff_hz: 1.5, beta: 0.01, d_cutoff_hz: 1.0 }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OneEuro3 {
    x: Option<[f32; 3]>,
    dx: [f32; 3],
}

fn alpha(cutoff: f32, dt: f32) -> f32 {
    let tau = 1.0 / (std::f32::consts::TAU * cutoff.max(1e-3));
    1.0 / (1.0 + tau / dt.max(1e-4))
}

impl OneEuro3 {
    pub fn filter(&mut self, x: [f32; 3], dt_s: f32, c: &OneEuroConfig) -> [f32; 3] {
        let Some(prev) = self.x else {
            self.x = Some(x);
            return x;
        };
        let ad = alpha(c.d_cutoff_hz, dt_s);
        let mut out = prev;
        let mut speed2 = 0.0;
        for i in 0..3 {
            let d = (x[i] - prev[i]) / dt_s.max(1e-4);
            self.dx[i] += ad * (d - self.dx[i]);
            speed2 += self.dx[i] * self.dx[i];
        }
        let a = alpha(c.min_cutoff_hz + c.beta * speed2.sqrt(), dt_s);
        for i in 0..3 {
            out[i] = prev[i] + a * (x[i] - prev[i]);
        }
        if out.iter().all(|v| v.is_finite()) {
            self.x = Some(out);
            out
        } else {
            *self = OneEuro3::default();
            x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooths_jitter_at_rest_and_keeps_up_when_fast() {
        let c = OneEuroConfig { enabled: true, ..Default::default() };
        let mut f = OneEuro3::default();
        let mut worst: f32 = 0.0;
        for i in 0..120 {
            let jitter = if i % 2 == 0 { 2.0 } else { -2.0 };
            let y = f.filter([jitter, 0.0, 0.0], 1.0 / 30.0, &c);
            if i > 30 {
                worst = worst.max(y[0].abs());
            }
        }
        assert!(worst < 1.0, "±2 mm jitter left at {worst}");
        let mut f = OneEuro3::default();
        let mut lag: f32 = 0.0;
        for i in 0..60 {
            let x = i as f32 * 50.0; // 1.5 m/s
            lag = x - f.filter([x, 0.0, 0.0], 1.0 / 30.0, &c)[0];
        }
        assert!(lag < 20.0, "lag {lag} mm at 1.5 m/s");
    }
}

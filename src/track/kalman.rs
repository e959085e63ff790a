//! A 3D constant-velocity Kalman filter (state x, y, z, vx, vy, vz; mm and mm/s).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kalman3 {
    pub x: Vector6<f32>,
    pub p: Matrix6<f32>,
}

/// Noise settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanNoise {
    /// Standard deviation of the acceleration driving the model (mm/s²).
    pub accel_mm_s2: f32,
    /// Standard deviation of a measurement (mm).
    pub measure_mm: f32,
}

impl Kalman3 {
    pub fn new(pos: [f32; 3], noise: &KalmanNoise) -> Self {
        let mut p = Matrix6::zeros();
        let r2 = noise.measure_mm * noise.measure_mm;
        for i in 0..3 {
            p[(i, i)] = r2;
            p[(i + 3, i + 3)] = 1000.0 * 1000.0; // unknown velocity: up to ~1 m/s
        }
        Kalman3 { x: Vector6::new(pos[0], pos[1], pos[2], 0.0, 0.0, 0.0), p }
    }

    pub fn pos(&self) -> [f32; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    pub fn vel(&self) -> [f32; 3] {
        [self.x[3], self.x[4], self.x[5]]
    }

    /// Predict `dt_s` ahead (white-noise acceleration model).
    pub fn predict(&mut self, dt_s: f32, noise: &KalmanNoise) {
        let dt = dt_s.clamp(0.0, 1.0);
        let mut f = Matrix6::identity();
        for i in 0..3 {
            f[(i, i + 3)] = dt;
        }
        let q = noise.accel_mm_s2 * noise.accel_mm_s2;
        let (dt2, dt3, dt4) = (dt * dt, dt * dt * dt, dt * dt * dt * dt);
        let mut qm = Matrix6::zeros();
        for i in 0..3 {
            qm[(i, i)] = dt4 / 4.0 * q;
            qm[(i, i + 3)] = dt3 / 2.0 * q;
            qm[(i + 3, i)] = dt3 / 2.0 * q;
            qm[(i + 3, i + 3)] = dt2 * q;
        }
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + qm;
    }

    /// Update with a position measurement. Returns false (and leaves the filter as it was)
    /// if the update would not be finite.
    pub fn update(&mut self, z: [f32; 3], noise: &KalmanNoise) -> bool {
        let r2 = noise.measure_mm * noise.measure_mm;
        let pxx: Matrix3<f32> = self.p.fixed_view::<3, 3>(0, 0).into_owned();
        let s = pxx + Matrix3::identity() * r2;
        let Some(s_inv) = s.try_inverse() else { return false };
        let ph: nalgebra::Matrix6x3<f32> = self.p.fixed_view::<6, 3>(0, 0).into_owned();
        let k = ph * s_inv;
        let y = Vector3::new(z[0] - self.x[0], z[1] - self.x[1], z[2] - self.x[2]);
        let x = self.x + k * y;
        let mut h = nalgebra::Matrix3x6::zeros();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        let p = (Matrix6::identity() - k * h) * self.p;
        let p = (p + p.transpose()) * 0.5;
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return false;
        }
        self.x = x;
        self.p = p;
        true
    }

    /// Positional uncertainty: the square root of the mean positional variance (mm).
    pub fn sigma_mm(&self) -> f32 {
        ((self.p[(0, 0)] + self.p[(1, 1)] + self.p[(2, 2)]) / 3.0).max(0.0).sqrt()
    }

    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite()) && self.p.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const N: KalmanNoise = KalmanNoise { accel_mm_s2: 20_000.0, measure_mm: 2.0 };

    #[test]
    fn follows_constant_velocity_and_learns_it() {
        let mut k = Kalman3::new([0.0, 0.0, 500.0], &N);
        for i in 1..60 {
            k.predict(1.0 / 30.0, &N);
            assert!(k.update([i as f32 * 10.0, 0.0, 500.0], &N));
        }
        assert!((k.vel()[0] - 300.0).abs() < 5.0, "{:?}", k.vel());
        assert!((k.pos()[0] - 590.0).abs() < 1.0);
    }

    proptest! {
        #[test]
        fn covariance_stays_symmetric_and_finite(steps in proptest::collection::vec((0.0f32..0.2, -2000.0f32..2000.0, -2000.0f32..2000.0, 100.0f32..4000.0), 1..60)) {
            let mut k = Kalman3::new([0.0, 0.0, 500.0], &N);
            for (dt, x, y, z) in steps {
                k.predict(dt, &N);
                k.update([x, y, z], &N);
                prop_assert!(k.is_finite());
                let asym = (k.p - k.p.transpose()).abs().max();
                prop_assert!(asym <= 1e-3 * k.p.abs().max().max(1.0));
                for i in 0..6 { prop_assert!(k.p[(i, i)] >= 0.0); }
            }
        }
    }
}

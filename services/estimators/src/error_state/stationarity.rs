//! Stationarity detector for zero-velocity and gravity updates.
//!
//! A sample is *still* when its bias-corrected specific force has the magnitude of gravity
//! within `max_specific_force_deviation_m_s2` and its bias-corrected rate is below
//! `max_angular_rate_rad_s`. The body is *stationary* once every sample has been still for
//! `min_still_time_s`; the hold time keeps the single quiet samples of a vibrating or swinging
//! body from counting. Like any IMU-only detector it cannot tell rest from perfectly steady
//! straight motion; the thresholds (see `StationaritySettings`) make that unlikely on a robot,
//! whose drive vibration exceeds them.

use super::nominal::CorrectedImu;
use super::settings::StationaritySettings;

#[derive(Debug, Clone, Copy)]
pub struct StationarityDetector {
    settings: StationaritySettings,
    still_for_s: f64,
}

impl StationarityDetector {
    pub fn new(settings: StationaritySettings) -> Self {
        Self {
            settings,
            still_for_s: 0.0,
        }
    }

    /// Takes one corrected IMU sample that covered `dt_s`.
    pub fn observe(&mut self, dt_s: f64, imu: &CorrectedImu, gravity_m_s2: f64) {
        let still = (imu.specific_force.norm() - gravity_m_s2).abs()
            <= self.settings.max_specific_force_deviation_m_s2
            && imu.angular_rate.norm() <= self.settings.max_angular_rate_rad_s;
        self.still_for_s = if still { self.still_for_s + dt_s } else { 0.0 };
    }

    pub fn is_stationary(&self) -> bool {
        self.still_for_s >= self.settings.min_still_time_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sample(f: [f64; 3], w: [f64; 3]) -> CorrectedImu {
        CorrectedImu {
            angular_rate: Vector3::from(w),
            specific_force: Vector3::from(f),
        }
    }

    #[test]
    fn stationary_only_after_the_hold_time_and_until_a_moving_sample() {
        let mut d = StationarityDetector::new(StationaritySettings::default());
        let rest = sample([0.03, -0.02, 9.83], [0.001, 0.0, -0.002]);
        for _ in 0..24 {
            d.observe(0.01, &rest, 9.81);
        }
        assert!(!d.is_stationary(), "0.24 s is shorter than the hold time");
        d.observe(0.01, &rest, 9.81);
        d.observe(0.01, &rest, 9.81);
        assert!(d.is_stationary());
        d.observe(0.01, &sample([0.0, 0.0, 9.81], [0.0, 0.0, 0.1]), 9.81);
        assert!(!d.is_stationary(), "a turn at 5.7 deg/s is motion");
        for _ in 0..30 {
            d.observe(0.01, &rest, 9.81);
        }
        d.observe(0.01, &sample([0.0, 0.0, 10.0], [0.0; 3]), 9.81);
        assert!(!d.is_stationary(), "a 0.19 m/s² vertical jolt is motion");
    }
}

//! Stationarity detector for zero-velocity and gravity updates.
//!
//! A sample is *still* when its bias-corrected specific force is within
//! `max_specific_force_deviation_m_s2` of what gravity alone gives at the estimated attitude,
//! `Rᵀ·(0, 0, g)`, and its bias-corrected rate is below `max_angular_rate_rad_s`. Comparing the
//! whole vector matters: a horizontal acceleration of 1 m/s² changes the norm of the specific
//! force by only 0.05 m/s², so a norm test would call a robot pulling away "still". The vector
//! comparison is widened by the filter's own tilt uncertainty (3σ·g), so that a filter that is
//! unsure of its tilt can still recognise rest and re-level itself; the innovation gate then
//! guards the updates. Before the filter knows its tilt at all, only the norm is compared. The body is *stationary* once every sample has been still for
//! `min_still_time_s`; the hold time keeps the single quiet samples of a vibrating or swinging
//! body from counting. Like any IMU-only detector it cannot tell rest from perfectly steady
//! straight motion; the thresholds (see `StationaritySettings`) make that unlikely on a robot,
//! whose drive vibration exceeds them.

use nalgebra::Vector3;

use super::covariance::CorrectedImu;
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

    /// Takes one corrected IMU sample that covered `dt_s`. `at_rest` is the specific force of a
    /// body at rest at the estimated attitude with the tilt's one-sigma uncertainty (rad), or
    /// `None` when the attitude is not known yet (then the norm is compared with
    /// `gravity_m_s2`).
    ///
    /// `noise` is the IMU's white-noise densities (accelerometer m/s²/√Hz, gyro rad/s/√Hz):
    /// a limit below four times a sample's noise (`4·N/√dt`, per axis) is raised to it, or at
    /// a high sample rate the noise alone would break every hold (an MPU-6050 at 200 Hz reads
    /// 0.055 m/s² per axis, and its 3-axis norm passes 0.15 m/s² on one sample in 16).
    pub fn observe(
        &mut self,
        dt_s: f64,
        imu: &CorrectedImu,
        at_rest: Option<(&Vector3<f64>, f64)>,
        gravity_m_s2: f64,
        noise: (f64, f64),
    ) {
        let per_sample = |density: f64| 4.0 * density / dt_s.max(1e-6).sqrt();
        let limit = self
            .settings
            .max_specific_force_deviation_m_s2
            .max(per_sample(noise.0));
        let rate_limit = self
            .settings
            .max_angular_rate_rad_s
            .max(per_sample(noise.1));
        let still_force = match at_rest {
            Some((expected, tilt_sigma_rad)) => {
                (imu.specific_force - expected).norm()
                    <= limit + 3.0 * tilt_sigma_rad * gravity_m_s2
            }
            None => (imu.specific_force.norm() - gravity_m_s2).abs() <= limit,
        };
        let still = still_force && imu.angular_rate.norm() <= rate_limit;
        self.still_for_s = if still { self.still_for_s + dt_s } else { 0.0 };
    }

    pub fn is_stationary(&self) -> bool {
        self.still_for_s >= self.settings.min_still_time_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            d.observe(0.01, &rest, None, 9.81, (0.0, 0.0));
        }
        assert!(!d.is_stationary(), "0.24 s is shorter than the hold time");
        d.observe(0.01, &rest, None, 9.81, (0.0, 0.0));
        d.observe(0.01, &rest, None, 9.81, (0.0, 0.0));
        assert!(d.is_stationary());
        d.observe(
            0.01,
            &sample([0.0, 0.0, 9.81], [0.0, 0.0, 0.1]),
            None,
            9.81,
            (0.0, 0.0),
        );
        assert!(!d.is_stationary(), "a turn at 5.7 °/s is motion");
        for _ in 0..30 {
            d.observe(0.01, &rest, None, 9.81, (0.0, 0.0));
        }
        d.observe(
            0.01,
            &sample([0.0, 0.0, 10.0], [0.0; 3]),
            None,
            9.81,
            (0.0, 0.0),
        );
        assert!(!d.is_stationary(), "a 0.19 m/s² vertical jolt is motion");
        let level = Vector3::new(0.0, 0.0, 9.81);
        for _ in 0..30 {
            d.observe(0.01, &rest, Some((&level, 0.0)), 9.81, (0.0, 0.0));
        }
        assert!(d.is_stationary());
        let pulling_away = sample([1.0, 0.0, 9.81], [0.0; 3]);
        d.observe(0.01, &pulling_away, None, 9.81, (0.0, 0.0));
        assert!(
            d.is_stationary(),
            "the norm test alone misses a forward pull"
        );
        d.observe(0.01, &pulling_away, Some((&level, 0.0)), 9.81, (0.0, 0.0));
        assert!(!d.is_stationary(), "the vector test sees it");
        for _ in 0..30 {
            d.observe(
                0.01,
                &pulling_away,
                Some((&level, 3f64.to_radians())),
                9.81,
                (0.0, 0.0),
            );
        }
        assert!(
            d.is_stationary(),
            "a filter unsure of its tilt by 3° cannot tell"
        );
    }
}

//! Zero-angular-rate update (ZARU): while the stationarity detector says the body is at rest,
//! the gyro reads its bias alone, `ω_m = b_g + n`, which observes the bias on every axis,
//! the vertical one included, which nothing else sees without a magnetometer. The attitude is
//! not touched: the measurement has no attitude column, but the covariance correlates the
//! attitude with the gyro bias the drive before was integrated with, and the optimal gain would
//! turn the heading by that correlation times the bias residual. The residual is mostly the
//! bias's own wander and the gyro's noise, not an error the drive carried, so the correction is a
//! jump (0.8° within a second of stopping on the simulator's manoeuvre), not information: the
//! attitude rows of the gain are zero. While nothing observes the heading, one part of it is
//! information: the heading error that the vertical bias error integrated since the last rest
//! (`Gain::heading_by_bias`; dead reckoning on the wheels, straight drive, 300 s: worst of 40
//! seeds 4.45 → 3.94 m).
//!
//! The noise is the gyro's white noise over the step, `N²/dt`, plus the settings'
//! `zero_rate_rad_s` for the slow rotation the detector lets through.

use nalgebra::Matrix3;

use super::covariance::{ATTITUDE, GYRO_BIAS};
use super::kalman::{Gain, Measurement};
use super::{Aid, ErrorStateEkf, Rejected, Update};

impl ErrorStateEkf {
    /// Applies a zero-angular-rate update with the latest IMU sample if the body is stationary;
    /// otherwise refuses with [`Rejected::NotStationary`] and leaves the state unchanged.
    pub fn update_zero_rate(&mut self) -> Result<Update, Rejected> {
        let (Some(gyro), true) = (self.last_gyro, self.is_stationary()) else {
            return Err(Rejected::NotStationary);
        };
        let white = self.settings.imu_noise.gyro_noise_density.powi(2) / self.last_dt_s.max(1e-4);
        let variance = white + self.settings.aiding_noise.zero_rate_rad_s.powi(2);
        let measurement = Measurement::<3> {
            jacobian: Self::select(&[GYRO_BIAS]),
            residual: gyro - self.nominal.gyro_bias,
            noise: Matrix3::identity() * variance,
            gain: match self.level_only() {
                Some(vertical) => Gain {
                    heading_by_bias: Some(vertical),
                    ..Gain::OPTIMAL
                },
                None => Gain {
                    frozen: &[ATTITUDE],
                    ..Gain::OPTIMAL
                },
            },
        };
        self.correct(Aid::ZeroRate, &measurement, None::<fn(&mut Self)>)
    }
}

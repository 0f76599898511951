//! Zero-velocity update (ZUPT): while the stationarity detector says the body is at rest, its
//! velocity is measured as zero with the settings' `zero_velocity_m_s` noise. While nothing
//! observes the heading it may not change it: the velocity error a yaw error builds in a turn or
//! an acceleration correlates the two, and a stop then turned that correlation into a yaw jump of
//! degrees (`Gain::level_only`).

use nalgebra::Matrix3;

use super::covariance::VELOCITY;
use super::kalman::{Gain, Measurement};
use super::{Aid, ErrorStateEkf, Rejected, Update};

impl ErrorStateEkf {
    /// Applies a zero-velocity update if the body is stationary (see
    /// [`is_stationary`](Self::is_stationary)); otherwise refuses with
    /// [`Rejected::NotStationary`] and leaves the state unchanged.
    pub fn update_zero_velocity(&mut self) -> Result<Update, Rejected> {
        if !self.is_stationary() {
            return Err(Rejected::NotStationary);
        }
        let sigma = self.settings.aiding_noise.zero_velocity_m_s;
        let measurement = Measurement::<3> {
            jacobian: Self::select(&[VELOCITY]),
            residual: -self.nominal.velocity,
            noise: Matrix3::identity() * sigma * sigma,
            gain: Gain {
                level_only: self.level_only(),
                ..Gain::OPTIMAL
            },
        };
        self.correct(Aid::ZeroVelocity, &measurement, None::<fn(&mut Self)>)
    }
}

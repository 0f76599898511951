//! Gravity (accelerometer tilt) update: at rest the accelerometer measures only the reaction to
//! gravity, `f_m = Rᵀ·(0, 0, g) + b_a`, which observes roll, pitch and the accelerometer bias.
//!
//! It is applied while the stationarity detector says the body is at rest: the detector's
//! norm test alone would pass a horizontal acceleration of 0.5 m/s² (its norm changes by only
//! 0.013 m/s²), which would tilt the estimate by 3°. The first gravity update of a filter that
//! was not aligned sets roll and pitch directly. With [`GravityInMotion`](super::GravityInMotion)
//! set it is also applied in motion, when ‖f‖ is about g, with wide noise and without touching the
//! accelerometer bias.
//!
//! With the local attitude error, `Rᵀ` becomes `(I − [δθ]×)·Rᵀ`, so
//! `∂h/∂δθ = [Rᵀ·(0, 0, g)]×` and `∂h/∂δb_a = I`.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::covariance::{skew, ACCEL_BIAS, ATTITUDE, N};
use super::kalman::{Gain, Measurement};
use super::{Aid, ErrorStateEkf, Rejected, Update};
use crate::attitude::tilt_from_specific_force;

impl ErrorStateEkf {
    /// Updates roll, pitch and the accelerometer bias from the latest IMU sample's specific
    /// force, if the body is stationary (or, with `gravity_in_motion` set, roll and pitch if its
    /// specific force is about g in size); otherwise refuses with [`Rejected::NotStationary`].
    pub fn update_gravity(&mut self) -> Result<Update, Rejected> {
        let Some(accel) = self.last_accel else {
            return Err(Rejected::NotStationary);
        };
        let g = self.settings.gravity_m_s2;
        let at_rest = self.is_stationary();
        let (sigma, gain) = match self.settings.gravity_in_motion {
            _ if at_rest => (
                self.settings.aiding_noise.gravity_m_s2,
                Gain {
                    level_only: self.level_only(),
                    ..Gain::OPTIMAL
                },
            ),
            Some(motion)
                if self.status.tilt_aligned
                    && ((accel - self.nominal.accel_bias).norm() - g).abs()
                        <= motion.max_deviation_m_s2 =>
            {
                // The body's own acceleration, modelled as white noise, would otherwise be
                // learnt as accelerometer bias (and the bias then tilts the next rest).
                (
                    motion.noise_m_s2,
                    Gain {
                        frozen: &[ACCEL_BIAS],
                        level_only: self.level_only(),
                        ..Gain::OPTIMAL
                    },
                )
            }
            _ => return Err(Rejected::NotStationary),
        };
        let tilt_sigma = self.settings.initial_sigma.tilt_rad;
        let adopt = move |filter: &mut Self| {
            if let Some((roll, pitch)) =
                tilt_from_specific_force(&(accel - filter.nominal.accel_bias))
            {
                let yaw = filter.euler().yaw;
                filter.nominal.attitude = crate::attitude::quaternion_from_euler(roll, pitch, yaw);
                let p = filter.covariance;
                filter.reset_block(
                    ATTITUDE,
                    [
                        tilt_sigma * tilt_sigma,
                        tilt_sigma * tilt_sigma,
                        p[(ATTITUDE + 2, ATTITUDE + 2)],
                    ],
                );
                filter.status.tilt_aligned = true;
            }
        };
        if !self.status.tilt_aligned {
            adopt(self);
            return Ok(Update {
                nis: 0.0,
                adopted: true,
            });
        }
        let up = Vector3::new(0.0, 0.0, g);
        let expected_body = self.nominal.attitude.inverse() * up;
        let mut jacobian = SMatrix::<f64, 3, N>::zeros();
        jacobian
            .fixed_view_mut::<3, 3>(0, ATTITUDE)
            .copy_from(&skew(&expected_body));
        jacobian
            .fixed_view_mut::<3, 3>(0, ACCEL_BIAS)
            .copy_from(&Matrix3::identity());
        let measurement = Measurement::<3> {
            jacobian,
            residual: accel - (expected_body + self.nominal.accel_bias),
            noise: Matrix3::identity() * sigma * sigma,
            gain,
        };
        self.correct(Aid::Gravity, &measurement, None::<fn(&mut Self)>)
    }
}

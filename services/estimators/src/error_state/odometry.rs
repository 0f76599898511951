//! Wheel odometry update (dissertation §1.2.3), in PX4's shape: one aiding source, one file.
//!
//! The wheels measure the body velocity `v_b = Rᵀ·v`: forward the wheels' mean rim speed, and,
//! for a wheeled robot that neither slides sideways nor leaves the ground, zero across and up
//! (the non-holonomic constraint, with the odometry's own lateral noise: a robot with wheel
//! odometry is a ground robot whatever the filter's `ground` setting). With the local attitude
//! error `R_true = R·(I + [δθ]×)`, `v_b,true ≈ v_b + Rᵀ·δv + [v_b]×·δθ` (as in `ground.rs`).
//! Like every velocity-only update it may not turn a heading nothing observes
//! (`Gain::level_only`): the position then follows the gyro's heading with the wheels' speed.
//! A run of gated speeds adopts the wheels' velocity (as GNSS does its fix).
//!
//! The yaw rate from the wheels, `(right − left)/track`, measures the gyro's vertical bias:
//! `ω_odo = (ω_gyro − b_g)·z + n`; like the zero-rate update it may turn an unobserved heading
//! only by what the bias error integrated (`Gain::heading_by_bias`). Its noise grows with the
//! speed (unequal wheel radii read as a turn) and with the turn rate (the track's error scales
//! it). Those two parts are the wheels' geometry, the same at every sample, so the update is
//! skipped once the filter knows the bias better than they are: it teaches the bias while the
//! robot turns on the spot or drives slowly, before a rest's zero-rate update pins it.

use nalgebra::{Matrix1, Matrix3, RowSVector, Vector1, Vector3};

use super::covariance::{GYRO_BIAS, VELOCITY};
use super::kalman::{Gain, Measurement};
use super::rejection::check_vector;
use super::{Aid, ErrorStateEkf, Rejected, Update};

/// Noise of the odometry measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryNoise {
    /// Forward speed, m/s: encoder quantisation over one sample and slip.
    pub forward_m_s: f64,
    /// Forward speed error per unit speed: the wheel-radius calibration's residual.
    pub forward_relative: f64,
    /// Lateral and vertical body velocity, m/s: side slip and suspension travel.
    pub lateral_m_s: f64,
    /// Yaw rate, rad/s: quantisation and slip over one sample.
    pub yaw_rate_rad_s: f64,
    /// Yaw-rate error per unit forward speed, rad/m: the difference of the two wheels'
    /// radius errors over the track.
    pub yaw_rate_per_speed_rad_m: f64,
    /// Yaw-rate error per unit yaw rate: the track's relative error.
    pub yaw_rate_relative: f64,
}

impl Default for OdometryNoise {
    /// A calibrated small robot (the simulator's `encoders` preset: 0.1 % radius, 0.5 % track,
    /// 0.5 % slip, 50 mm wheels, 1024 counts at 50 Hz).
    fn default() -> Self {
        Self {
            forward_m_s: 0.01,
            forward_relative: 2e-3,
            lateral_m_s: 0.02,
            yaw_rate_rad_s: 0.05,
            yaw_rate_per_speed_rad_m: 0.01,
            yaw_rate_relative: 0.01,
        }
    }
}

/// Fastest plausible wheel speed, m/s, and yaw rate, rad/s, the filter takes.
const MAX_SPEED_M_S: f64 = 100.0;
const MAX_YAW_RATE_RAD_S: f64 = 40.0;

impl ErrorStateEkf {
    /// Updates with the wheels' forward speed (m/s) and, when given, yaw rate (rad/s, about
    /// the body's vertical), with the settings' `odometry` noise.
    pub fn update_odometry(
        &mut self,
        forward_speed_m_s: f64,
        yaw_rate_rad_s: Option<f64>,
    ) -> Result<Update, Rejected> {
        let checked = check_vector(
            "odometry forward speed",
            &Vector3::new(forward_speed_m_s, 0.0, 0.0),
            MAX_SPEED_M_S,
        )
        .and_then(|()| {
            yaw_rate_rad_s.map_or(Ok(()), |w| {
                check_vector(
                    "odometry yaw rate",
                    &Vector3::new(0.0, 0.0, w),
                    MAX_YAW_RATE_RAD_S,
                )
            })
        });
        self.refuse_bad(checked)?;
        let noise = self.settings.odometry;
        let update = self.update_wheel_velocity(forward_speed_m_s, &noise)?;
        if let (Some(w), Some(gyro)) = (yaw_rate_rad_s, self.last_gyro) {
            // A gated yaw rate leaves the velocity update standing.
            let _ = self.update_wheel_yaw_rate(w, forward_speed_m_s, &gyro, &noise);
        }
        Ok(update)
    }

    fn update_wheel_velocity(
        &mut self,
        forward_speed_m_s: f64,
        noise: &OdometryNoise,
    ) -> Result<Update, Rejected> {
        let (v_b, jacobian) = self.body_velocity([0, 1, 2]);
        let forward_sigma = noise.forward_m_s + noise.forward_relative * forward_speed_m_s.abs();
        let measurement = Measurement::<3> {
            jacobian,
            residual: Vector3::new(forward_speed_m_s, 0.0, 0.0) - v_b,
            noise: Matrix3::from_diagonal(&Vector3::new(
                forward_sigma.powi(2),
                noise.lateral_m_s.powi(2),
                noise.lateral_m_s.powi(2),
            )),
            gain: Gain {
                level_only: self.level_only(),
                ..Gain::OPTIMAL
            },
        };
        // A run of gated speeds means the filter's velocity left the wheels' (a drift the
        // gate then keeps out for good): take the wheels' velocity along the body's axis.
        let sigma2 = forward_sigma.powi(2).max(noise.lateral_m_s.powi(2));
        let adopt = move |filter: &mut Self| {
            filter.nominal.velocity =
                filter.nominal.attitude * Vector3::new(forward_speed_m_s, 0.0, 0.0);
            filter.reset_block(VELOCITY, [sigma2; 3]);
        };
        self.correct(Aid::Odometry, &measurement, Some(adopt))
    }

    fn update_wheel_yaw_rate(
        &mut self,
        yaw_rate_rad_s: f64,
        forward_speed_m_s: f64,
        gyro: &Vector3<f64>,
        noise: &OdometryNoise,
    ) -> Result<Update, Rejected> {
        let mut jacobian = RowSVector::<f64, { super::N }>::zeros();
        jacobian[GYRO_BIAS + 2] = -1.0;
        let predicted = gyro.z - self.nominal.gyro_bias.z;
        // The speed's and the turn's parts of the error are the wheels' geometry (the radii's
        // difference, the track): the same at every sample, so averaging samples does not
        // shrink them. Once the filter knows the bias better than they are, the wheels can only
        // bias it (a drive begun in motion, 3 m/s with 0.2 % unequal radii, learnt a 0.02 rad/s
        // false bias and ended 17 m off; at rest the zero-rate update sets it first).
        let systematic = noise.yaw_rate_per_speed_rad_m * forward_speed_m_s.abs()
            + noise.yaw_rate_relative * yaw_rate_rad_s.abs();
        let bias_sigma = self.covariance[(GYRO_BIAS + 2, GYRO_BIAS + 2)].sqrt();
        if bias_sigma <= systematic {
            return Err(Rejected::NotInformative {
                aid: Aid::OdometryYawRate,
                systematic,
                sigma: bias_sigma,
            });
        }
        let sigma = noise.yaw_rate_rad_s + systematic;
        let measurement = Measurement::<1> {
            jacobian,
            residual: Vector1::new(yaw_rate_rad_s - predicted),
            noise: Matrix1::new(sigma * sigma),
            gain: Gain {
                heading_by_bias: self.level_only(),
                ..Gain::OPTIMAL
            },
        };
        self.correct(Aid::OdometryYawRate, &measurement, None::<fn(&mut Self)>)
    }
}

//! GNSS position and velocity update.
//!
//! The caller converts the fix into ENU metres from the filter's reference point (and the
//! receiver's north-east-down velocity into ENU). The antenna is taken to be at the IMU: a lever
//! arm is not modelled. The first fix initialises position (and velocity) directly.

use nalgebra::{SMatrix, SVector, Vector3};

use super::covariance::{POSITION, VELOCITY};
use super::kalman::{Gain, Measurement};
use super::rejection::check_vector;
use super::{Aid, ErrorStateEkf, Rejected, Update};

/// Farthest plausible fix from the reference point, m: beyond 1000 km a local tangent plane is
/// no longer a usable ENU frame.
const MAX_DISTANCE_M: f64 = 1e6;
/// Fastest plausible GNSS velocity per axis, m/s: the export limit of receivers (1000 knots).
const MAX_VELOCITY_M_S: f64 = 515.0;

impl ErrorStateEkf {
    /// Updates with a GNSS fix: `position_m` in ENU from the reference point and, when the
    /// receiver gives it, `velocity_m_s` in ENU. The noise is the settings' `aiding_noise`.
    pub fn update_gnss(
        &mut self,
        position_m: &Vector3<f64>,
        velocity_m_s: Option<&Vector3<f64>>,
    ) -> Result<Update, Rejected> {
        let checked = check_vector("GNSS position", position_m, MAX_DISTANCE_M).and_then(|()| {
            velocity_m_s.map_or(Ok(()), |v| {
                check_vector("GNSS velocity", v, MAX_VELOCITY_M_S)
            })
        });
        self.refuse_bad(checked)?;
        let noise = self.settings.aiding_noise;
        let (position, velocity) = (*position_m, velocity_m_s.copied());
        let adopt = move |filter: &mut Self| {
            filter.nominal.position = position;
            filter.reset_block(POSITION, [noise.gnss_position_m.powi(2); 3]);
            if let Some(v) = velocity {
                filter.nominal.velocity = v;
                filter.reset_block(VELOCITY, [noise.gnss_velocity_m_s.powi(2); 3]);
            }
            filter.status.position_aligned = true;
        };
        if !self.status.position_aligned {
            adopt(self);
            return Ok(Update {
                nis: 0.0,
                adopted: true,
            });
        }
        let position_residual = position - self.nominal.position;
        match velocity {
            None => {
                let measurement = Measurement::<3> {
                    jacobian: Self::select(&[POSITION]),
                    residual: position_residual,
                    noise: SMatrix::<f64, 3, 3>::identity() * noise.gnss_position_m.powi(2),
                    gain: Gain::OPTIMAL,
                };
                self.correct(Aid::Gnss, &measurement, Some(adopt))
            }
            Some(v) => {
                let dv = v - self.nominal.velocity;
                let dp = position_residual;
                let residual = SVector::<f64, 6>::new(dp.x, dp.y, dp.z, dv.x, dv.y, dv.z);
                let mut variances = SVector::<f64, 6>::repeat(noise.gnss_position_m.powi(2));
                variances
                    .fixed_rows_mut::<3>(3)
                    .fill(noise.gnss_velocity_m_s.powi(2));
                let measurement = Measurement::<6> {
                    jacobian: Self::select::<6>(&[POSITION, VELOCITY]),
                    residual,
                    noise: SMatrix::<f64, 6, 6>::from_diagonal(&variances),
                    gain: Gain::OPTIMAL,
                };
                self.correct(Aid::Gnss, &measurement, Some(adopt))
            }
        }
    }
}

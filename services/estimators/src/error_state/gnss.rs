//! GNSS position and velocity update.
//!
//! The caller converts the fix into ENU metres from the filter's reference point (and the
//! receiver's north-east-down velocity into ENU). The antenna is taken to be at the IMU: a lever
//! arm is not modelled. The first fix initialises position (and velocity) directly.
//!
//! The position is measured as `p + b_p + n`: the receiver's error b_p is a state (first-order
//! Markov, `covariance.rs`), only the fix-to-fix part n is measurement noise. Taking the whole
//! 6.3 m as independent at 5 Hz made the filter believe the fixes to centimetres within a
//! minute, so their slow wander (correlated over ~100 s) was read as the body's acceleration and
//! tilted it (pitch 0.26° RMS with GNSS against 0.04° without, on the straight drive).
//!
//! While the body is at rest a fix may not change the accelerometer bias (a Schmidt "consider"
//! state: its uncertainty is in the innovation covariance, and the Joseph form keeps the
//! covariance right for the restricted gain). At rest the gravity update measures the bias and
//! the tilt together at the IMU's rate, and only their sum; a fix sees the bias only through the
//! correlations the drive before built, and what it moves there the next gravity updates take
//! out of the tilt: the split of the sum between tilt and bias, which the fixes in motion see
//! only weakly on a straight drive, then wandered with the receiver's noise at every stop.
//! Simulator's straight drive, 8 seeds, pitch RMS with GNSS over without: worst 1.65 → 1.30
//! (`tests/error_state_gnss_tilt.rs`). In motion the fixes keep the full gain: the bias is seen
//! there through the velocity it integrates, and turns separate it from the tilt.

use nalgebra::{SMatrix, SVector, Vector3};

use super::covariance::{ACCEL_BIAS, GNSS_BIAS, POSITION, VELOCITY};
use super::kalman::{Gain, Measurement};
use super::rejection::check_vector;
use super::{Aid, ErrorStateEkf, Rejected, Update};

/// Farthest plausible fix from the reference point, m: beyond 1000 km a local tangent plane is
/// no longer a usable ENU frame.
const MAX_DISTANCE_M: f64 = 1e6;
/// Fastest plausible GNSS velocity per axis, m/s: the export limit of receivers (1000 knots).
const MAX_VELOCITY_M_S: f64 = 515.0;
/// Slowest horizontal GNSS velocity whose direction shows the heading, m/s (its noise is
/// 0.09 m/s per axis: at 1 m/s the direction is good to about 7°).
const MIN_HEADING_SPEED_M_S: f64 = 1.0;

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
        let white = noise.gnss_position_white_m.powi(2);
        let adopt = move |filter: &mut Self| {
            filter.nominal.position = position;
            filter.reset_block(POSITION, [white; 3]);
            // The frame's origin is the first fix, so its error is zero by definition; a
            // reset afterwards starts a fresh receiver error.
            filter.nominal.gnss_bias = Vector3::zeros();
            filter.reset_block(GNSS_BIAS, [0.0; 3]);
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
        // A velocity while moving shows which way the body goes: the heading is observed.
        let heading_seen = velocity.is_some_and(|v| v.xy().norm() > MIN_HEADING_SPEED_M_S);
        let position_residual = position - (self.nominal.position + self.nominal.gnss_bias);
        let update = match velocity {
            None => {
                let mut jacobian = Self::select::<3>(&[POSITION]);
                jacobian += Self::select::<3>(&[GNSS_BIAS]);
                let measurement = Measurement::<3> {
                    jacobian,
                    residual: position_residual,
                    noise: SMatrix::<f64, 3, 3>::identity() * white,
                    gain: self.gnss_gain(),
                };
                self.correct(Aid::Gnss, &measurement, Some(adopt))
            }
            Some(v) => {
                let dv = v - self.nominal.velocity;
                let dp = position_residual;
                let residual = SVector::<f64, 6>::new(dp.x, dp.y, dp.z, dv.x, dv.y, dv.z);
                let mut variances = SVector::<f64, 6>::repeat(white);
                variances
                    .fixed_rows_mut::<3>(3)
                    .fill(noise.gnss_velocity_m_s.powi(2));
                let mut jacobian = Self::select::<6>(&[POSITION, VELOCITY]);
                for i in 0..3 {
                    jacobian[(i, GNSS_BIAS + i)] = 1.0;
                }
                let measurement = Measurement::<6> {
                    jacobian,
                    residual,
                    noise: SMatrix::<f64, 6, 6>::from_diagonal(&variances),
                    gain: self.gnss_gain(),
                };
                self.correct(Aid::Gnss, &measurement, Some(adopt))
            }
        }?;
        if heading_seen {
            self.heading_aided();
        }
        Ok(update)
    }

    /// The gain of a fix: at rest the accelerometer bias is a consider state (module docs).
    fn gnss_gain(&self) -> Gain {
        if self.is_stationary() {
            Gain {
                frozen: &[ACCEL_BIAS],
                ..Gain::OPTIMAL
            }
        } else {
            Gain::OPTIMAL
        }
    }
}

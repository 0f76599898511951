//! What the attitude adapters share about their newest samples: which magnetometer field goes
//! with an IMU sample, how each sample reaches a filter that steps on IMU samples, and how far
//! an attitude is carried forward past its IMU sample.

use nalgebra::{UnitQuaternion, Vector3};

use crate::engine::estimator::Handled;
use crate::engine::sample::{ImuSample, MagSample, Sample};

/// The longest a state is carried forward past its newest IMU sample, s.
pub const MAX_EXTRAPOLATION_S: f64 = 0.05;

/// A magnetometer field older than this (relative to the IMU sample) is not used, s.
pub const MAG_MAX_AGE_S: f64 = 0.1;

/// The field of `newest` if it is recent enough to be used with `imu`.
pub fn field_for(newest: Option<MagSample>, imu: &ImuSample) -> Option<Vector3<f64>> {
    newest
        .filter(|m| (imu.t_s - m.t_s).abs() <= MAG_MAX_AGE_S)
        .map(|m| m.field_ut)
}

/// The newest IMU and magnetometer samples of an attitude filter that takes one step per IMU
/// sample, with the newest field when it is recent enough.
#[derive(Debug, Default)]
pub struct AttitudeInputs {
    /// The IMU sample of the filter's last step.
    pub newest_imu: Option<ImuSample>,
    newest_mag: Option<MagSample>,
}

impl AttitudeInputs {
    /// Hands an IMU sample to `step` (time, specific force, rate, field; it says whether the
    /// filter took it) and keeps a magnetometer sample for the next steps.
    pub fn handle(
        &mut self,
        sample: &Sample,
        step: impl FnOnce(f64, &Vector3<f64>, &Vector3<f64>, Option<&Vector3<f64>>) -> bool,
    ) -> Handled {
        match sample {
            Sample::Imu(imu) => {
                let mag = field_for(self.newest_mag, imu);
                if step(
                    imu.t_s,
                    &imu.specific_force,
                    &imu.angular_rate,
                    mag.as_ref(),
                ) {
                    self.newest_imu = Some(*imu);
                    Handled::Used
                } else {
                    Handled::Refused
                }
            }
            // Counted as used when it is: the field enters through the next IMU steps.
            Sample::Magnetometer(m) => {
                self.newest_mag = Some(*m);
                Handled::Used
            }
            _ => Handled::Ignored,
        }
    }
}

/// `attitude` (at `imu`'s time) carried forward to `t_s` at the bias-corrected `rate`, for at
/// most [`MAX_EXTRAPOLATION_S`]: so every estimate refers to its own tick time.
pub fn carried_to(
    attitude: UnitQuaternion<f64>,
    rate: &Vector3<f64>,
    imu: &ImuSample,
    t_s: f64,
) -> UnitQuaternion<f64> {
    let ahead_s = (t_s - imu.t_s).clamp(0.0, MAX_EXTRAPOLATION_S);
    attitude * UnitQuaternion::from_scaled_axis(rate * ahead_s)
}

//! The attitude MEKF ([`crate::mekf`]) behind the engine's interface: every IMU sample is one
//! filter step, with the newest magnetometer field if it is recent enough.

use nalgebra::UnitQuaternion;

use crate::complementary::Euler;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::{ImuSample, MagSample, Sample};
use crate::mekf::{Mekf as Filter, MekfSettings};

/// The longest a state is carried forward past its newest IMU sample, s.
const MAX_EXTRAPOLATION_S: f64 = 0.05;

/// A magnetometer field older than this (relative to the IMU sample) is not used, s.
const MAG_MAX_AGE_S: f64 = 0.1;

pub struct Mekf {
    filter: Filter,
    newest_imu: Option<ImuSample>,
    newest_mag: Option<MagSample>,
}

impl Mekf {
    pub fn new(settings: &MekfSettings) -> Self {
        Self {
            filter: Filter::new(*settings),
            newest_imu: None,
            newest_mag: None,
        }
    }
}

impl Estimator for Mekf {
    fn kind(&self) -> &'static str {
        "mekf"
    }

    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        match sample {
            Sample::Imu(imu) => {
                let mag = self
                    .newest_mag
                    .filter(|m| (imu.t_s - m.t_s).abs() <= MAG_MAX_AGE_S)
                    .map(|m| m.field_ut);
                if self.filter.update(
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

    /// The attitude refers to the newest IMU sample; it is carried forward to the tick with
    /// that sample's bias-corrected rate (at most `MAX_EXTRAPOLATION_S`).
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = self.newest_imu?;
        let ahead_s = (t_s - imu.t_s).clamp(0.0, MAX_EXTRAPOLATION_S);
        let rate = imu.angular_rate - self.filter.gyro_bias();
        let q = self.filter.attitude() * UnitQuaternion::from_scaled_axis(rate * ahead_s);
        let mut estimate = Estimate::attitude_only(t_s, Euler::of(&q), rate);
        let corrected = imu.specific_force - self.filter.accel_bias();
        estimate.set_acceleration_from(&corrected, self.filter.settings().gravity_m_s2);
        let variance = self.filter.attitude_variance();
        estimate.covariance_diagonal[..3].copy_from_slice(variance.as_slice());
        Some(estimate)
    }
}

//! The attitude MEKF ([`crate::mekf`]) behind the engine's interface: every IMU sample is one
//! filter step, with the newest magnetometer field if it is recent enough.

use super::newest::{carried_to, field_for};
use crate::complementary::Euler;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::{ImuSample, MagSample, Sample};
use crate::mekf::{Mekf as Filter, MekfSettings};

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
                let mag = field_for(self.newest_mag, imu);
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
    /// that sample's bias-corrected rate (at most `newest::MAX_EXTRAPOLATION_S`).
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = self.newest_imu?;
        let rate = imu.angular_rate - self.filter.gyro_bias();
        let q = carried_to(self.filter.attitude(), &rate, &imu, t_s);
        let mut estimate = Estimate::attitude_only(t_s, Euler::of(&q), rate);
        let corrected = imu.specific_force - self.filter.accel_bias();
        estimate.set_acceleration_from(&corrected, self.filter.settings().gravity_m_s2);
        let variance = self.filter.attitude_variance();
        estimate.covariance_diagonal[..3].copy_from_slice(variance.as_slice());
        Some(estimate)
    }
}

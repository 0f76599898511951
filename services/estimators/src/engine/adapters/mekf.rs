//! The attitude MEKF ([`crate::mekf`]) behind the engine's interface: every IMU sample is one
//! filter step, with the newest magnetometer field if it is recent enough.

use super::newest::{carried_to, AttitudeInputs};
use crate::complementary::Euler;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::Sample;
use crate::mekf::{Mekf as Filter, MekfSettings};

pub struct Mekf {
    filter: Filter,
    inputs: AttitudeInputs,
}

impl Mekf {
    pub fn new(settings: &MekfSettings) -> Self {
        Self {
            filter: Filter::new(*settings),
            inputs: AttitudeInputs::default(),
        }
    }
}

impl Estimator for Mekf {
    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        let filter = &mut self.filter;
        self.inputs
            .handle(sample, |t_s, f, w, mag| filter.update(t_s, f, w, mag))
    }

    /// The attitude refers to the newest IMU sample; it is carried forward to the tick with
    /// that sample's bias-corrected rate (at most `newest::MAX_EXTRAPOLATION_S`).
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = self.inputs.newest_imu?;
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

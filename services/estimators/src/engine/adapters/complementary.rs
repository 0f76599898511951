//! The complementary filter (§5.3, eq. 5.18) behind the engine's interface: every IMU sample is
//! one filter step, with the newest magnetometer field if it is recent enough.

use crate::complementary::{ComplementaryFilter, ComplementarySettings, Euler};
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{ComplementaryConfig, Estimator, Handled};
use crate::engine::sample::Sample;

use super::newest::{carried_to, AttitudeInputs};

pub struct Complementary {
    filter: ComplementaryFilter,
    attitude_variance: Option<f64>,
    gravity_m_s2: f64,
    inputs: AttitudeInputs,
}

impl Complementary {
    pub fn new(config: &ComplementaryConfig) -> Self {
        Self {
            filter: ComplementaryFilter::new({
                let defaults = ComplementarySettings::default();
                ComplementarySettings {
                    tau_s: config.tau_s,
                    accel_gate_rad: config.accel_gate_rad.unwrap_or(defaults.accel_gate_rad),
                    // No bias may be learnt: the integral branch is off.
                    max_bias_rad_s: if config.learn_gyro_bias {
                        defaults.max_bias_rad_s
                    } else {
                        0.0
                    },
                    ..defaults
                }
            }),
            attitude_variance: config.attitude_variance,
            gravity_m_s2: config.gravity_m_s2,
            inputs: AttitudeInputs::default(),
        }
    }
}

impl Estimator for Complementary {
    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        let filter = &mut self.filter;
        self.inputs
            .handle(sample, |t_s, f, w, mag| filter.update(t_s, f, w, mag))
    }

    /// The filter's attitude refers to the newest IMU sample; it is carried forward to the tick
    /// with that sample's bias-corrected rate (at most `newest::MAX_EXTRAPOLATION_S`), so every estimate refers to
    /// its own tick time.
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = self.inputs.newest_imu?;
        let rate = imu.angular_rate - self.filter.bias();
        let q = carried_to(self.filter.attitude(), &rate, &imu, t_s);
        let mut estimate = Estimate::attitude_only(t_s, Euler::of(&q), rate);
        estimate.set_acceleration_from(&imu.specific_force, self.gravity_m_s2);
        if let Some(variance) = self.attitude_variance {
            estimate.covariance_diagonal[..3].fill(variance);
        }
        Some(estimate)
    }
}

//! The complementary filter (§5.3, eq. 5.18) behind the engine's interface: every IMU sample is
//! one filter step, with the newest magnetometer field if it is recent enough.

use crate::complementary::{ComplementaryFilter, ComplementarySettings, Euler};
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{ComplementaryConfig, Estimator, Handled};
use crate::engine::sample::{ImuSample, MagSample, Sample};

use super::newest::{carried_to, field_for};

pub struct Complementary {
    filter: ComplementaryFilter,
    attitude_variance: Option<f64>,
    gravity_m_s2: f64,
    newest_imu: Option<ImuSample>,
    newest_mag: Option<MagSample>,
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
            newest_imu: None,
            newest_mag: None,
        }
    }
}

impl Estimator for Complementary {
    fn kind(&self) -> &'static str {
        "complementary"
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

    /// The filter's attitude refers to the newest IMU sample; it is carried forward to the tick
    /// with that sample's bias-corrected rate (at most `newest::MAX_EXTRAPOLATION_S`), so every estimate refers to
    /// its own tick time.
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = self.newest_imu?;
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

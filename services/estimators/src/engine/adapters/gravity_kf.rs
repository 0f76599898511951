//! The gravity-vector Kalman filter (§5.4.4) behind the engine's interface: each IMU sample
//! propagates with its rate over the step since the previous one and corrects with its specific
//! force. Roll and pitch come from the filtered gravity direction; yaw is the integrated rate
//! (gravity does not observe it), so its variance is reported as not estimated.

use super::imu_steps::{new_reset, ImuSteps};
use crate::complementary::Euler;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::Sample;
use crate::gravity_kf::{GravityKf, GravityKfSettings};

pub struct GravityKfAdapter {
    filter: GravityKf,
    steps: ImuSteps,
    resets_seen: u64,
}

impl GravityKfAdapter {
    pub fn new(settings: &GravityKfSettings) -> Self {
        Self {
            filter: GravityKf::new(*settings),
            steps: ImuSteps::default(),
            resets_seen: 0,
        }
    }
}

impl Estimator for GravityKfAdapter {
    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        let Sample::Imu(imu) = sample else {
            return Handled::Ignored;
        };
        let previous_rate = self.steps.newest().map(|p| p.angular_rate);
        if let (Some(dt), Some(w)) = (self.steps.step(imu), previous_rate) {
            // The rate held over the step is the one at its start.
            if self.filter.predict(dt, &w).is_err() {
                return Handled::Refused;
            }
        }
        // A gated accelerometer reading (the robot accelerating) still propagated the state.
        let updated = self.filter.update_accel(&imu.specific_force).is_ok();
        Handled::after_update(updated, self.filter.status().initialised)
    }

    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = *self.steps.newest()?;
        let (roll, pitch, yaw) = self.filter.euler()?;
        let mut estimate =
            Estimate::attitude_only(t_s, Euler { roll, pitch, yaw }, imu.angular_rate);
        estimate.set_acceleration_from(&imu.specific_force, self.filter.settings().gravity_m_s2);
        // First order: an error of f across its direction turns it by (error / |f|) rad.
        let p = self.filter.covariance();
        let f2 = self.filter.state().norm_squared().max(1e-6);
        estimate.covariance_diagonal[0] = p[(1, 1)] / f2;
        estimate.covariance_diagonal[1] = p[(0, 0)] / f2;
        estimate.diverged_reset = new_reset(self.filter.status().resets, &mut self.resets_seen);
        Some(estimate)
    }
}

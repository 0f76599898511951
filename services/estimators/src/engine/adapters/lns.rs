//! The LNS 21-state EKF (§6.5) behind the engine's interface: every IMU sample is one predict
//! over the step since the previous sample and one update with its six readings. Velocity and
//! position are the filter's odometry (speed along the heading, 2-D track in ENU; height is
//! not estimated, 0); their variances are not estimated by the filter.

use nalgebra::Vector3;

use super::imu_steps::{new_reset, ImuSteps};
use crate::complementary::Euler;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::Sample;
use crate::lns::model::{ALPHA, BETA, CHI, GYRO_ERROR};
use crate::lns::{LnsFilter, LnsSettings};

pub struct LnsAdapter {
    filter: LnsFilter,
    steps: ImuSteps,
    resets_seen: u64,
}

impl LnsAdapter {
    pub fn new(settings: &LnsSettings) -> Self {
        Self {
            filter: LnsFilter::new(*settings),
            steps: ImuSteps::default(),
            resets_seen: 0,
        }
    }
}

impl Estimator for LnsAdapter {
    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        let Sample::Imu(imu) = sample else {
            return Handled::Ignored;
        };
        if let Some(dt) = self.steps.step(imu) {
            if self.filter.predict(dt).is_err() {
                return Handled::Refused;
            }
        }
        // Gated: the prediction stands, the sample still moved the filter on in time.
        let updated = self
            .filter
            .update_imu(&imu.specific_force, &imu.angular_rate)
            .is_ok();
        Handled::after_update(updated, self.filter.status().initialised)
    }

    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = *self.steps.newest()?;
        let (roll, pitch, yaw) = self.filter.euler()?;
        let x = self.filter.state();
        // The gyro error in the dissertation's axes (x right, y forward, z up) to FLU.
        let gyro_error = Vector3::new(x[GYRO_ERROR + 1], -x[GYRO_ERROR], x[GYRO_ERROR + 2]);
        let mut estimate = Estimate::attitude_only(
            t_s,
            Euler { roll, pitch, yaw },
            imu.angular_rate - gyro_error,
        );
        estimate.set_acceleration_from(&imu.specific_force, self.filter.settings().gravity_m_s2);
        let odometry = self.filter.odometry();
        let (s, c) = yaw.sin_cos();
        estimate.velocity = Some(Vector3::new(c, s, 0.0) * odometry.speed_m_s);
        estimate.position = Some(Vector3::new(
            odometry.position_en_m.x,
            odometry.position_en_m.y,
            0.0,
        ));
        let p = self.filter.covariance();
        let d = &mut estimate.covariance_diagonal;
        d[0] = p[(CHI, CHI)];
        d[1] = p[(BETA, BETA)];
        d[2] = p[(ALPHA, ALPHA)];
        d[9] = p[(GYRO_ERROR + 1, GYRO_ERROR + 1)];
        d[10] = p[(GYRO_ERROR, GYRO_ERROR)];
        d[11] = p[(GYRO_ERROR + 2, GYRO_ERROR + 2)];
        estimate.diverged_reset = new_reset(self.filter.status().resets, &mut self.resets_seen);
        Some(estimate)
    }
}

//! The `sim` source: a driver's sensor simulated by `shmfusion-sim`, from the trajectory and
//! device of its `[process.sim]` table.
//!
//! Every simulated driver of a pipeline evaluates the same trajectory at `t − epoch` with the
//! motion epoch that `shmfusion up` hands to all of them, so the IMU, the magnetometer and the
//! GNSS receiver describe the same body at the same instant. Each draws its noise from its own
//! random stream (seed + process name). The noise is stepped by the real interval between
//! samples, so a stalled tick gives the right amount of drift.

use shm_types::TruthSample;
use shmfusion_config::SimSettings;
use shmfusion_sim::{SensorSample, SimSensor, Trajectory, Truth};

/// Seconds from the motion epoch to `t_ns`.
pub fn motion_time(epoch_ns: u64, t_ns: u64) -> f64 {
    (t_ns as i128 - epoch_ns as i128) as f64 * 1e-9
}

/// One driver's simulated sensor.
pub struct SimSource {
    trajectory: Trajectory,
    sensor: SimSensor,
    epoch_ns: u64,
    nominal_period_s: f64,
    last_ns: Option<u64>,
}

impl SimSource {
    /// The sensor `device` of process `name`, sampled at `rate_hz`, on the motion epoch
    /// `epoch_ns`.
    pub fn new(
        name: &str,
        settings: &SimSettings,
        device: shmfusion_sim::SensorSettings,
        rate_hz: f64,
        epoch_ns: u64,
    ) -> Self {
        Self {
            trajectory: settings.trajectory(),
            sensor: SimSensor::new(device, name, settings.seed, settings.device_errors),
            epoch_ns,
            nominal_period_s: 1.0 / rate_hz,
            last_ns: None,
        }
    }

    /// The sample acquired at `t_ns` (`CLOCK_MONOTONIC`) and the truth at that instant.
    pub fn acquire(&mut self, t_ns: u64) -> (SensorSample, Truth) {
        let dt = match self.last_ns {
            Some(last) if t_ns > last => (t_ns - last) as f64 * 1e-9,
            _ => self.nominal_period_s,
        };
        self.last_ns = Some(t_ns);
        let truth = self.trajectory.truth(motion_time(self.epoch_ns, t_ns));
        (self.sensor.sample(&truth, dt), truth)
    }
}

/// The truth as published on the truth channel, stamped `t_ns`.
pub fn truth_sample(truth: &Truth, t_ns: u64) -> TruthSample {
    let q = truth.attitude.quaternion();
    let mut sample = TruthSample {
        attitude_wxyz: [q.w, q.i, q.j, q.k],
        roll_rad: truth.euler_rad.x,
        pitch_rad: truth.euler_rad.y,
        yaw_rad: truth.euler_rad.z,
        angular_rate_rad_s: truth.angular_rate_rad_s.into(),
        specific_force_m_s2: truth.specific_force_m_s2.into(),
        acceleration_m_s2: truth.acceleration_m_s2.into(),
        velocity_m_s: truth.velocity_m_s.into(),
        position_m: truth.position_m.into(),
        ..Default::default()
    };
    sample.header.sample_ns = t_ns;
    sample
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_config::{SensorKind, SimScenario};
    use shmfusion_sim::Scenario;

    /// Two drivers of the same pipeline see the same body: the magnetometer's heading matches
    /// the IMU's truth at the same instant.
    #[test]
    fn drivers_on_one_epoch_agree_on_the_motion() {
        let epoch = 1_000_000_000;
        let mut imu = SimSource::new(
            "imu",
            &SimSettings::default_for(SensorKind::Imu),
            SimSettings::default_for(SensorKind::Imu).preset.settings(),
            200.0,
            epoch,
        );
        let mut mag = SimSource::new(
            "magnetometer",
            &SimSettings::default_for(SensorKind::Magnetometer),
            SimSettings::default_for(SensorKind::Magnetometer)
                .preset
                .settings(),
            50.0,
            epoch,
        );
        let t = epoch + 15_500_000_000; // during the yaw excursion
        let (_, a) = imu.acquire(t);
        let (m, b) = mag.acquire(t);
        assert_eq!(a, b);
        let SensorSample::Magnetometer(m) = m else {
            panic!()
        };
        let expected = Scenario::Tilt.trajectory(1).truth(motion_time(epoch, t));
        let field = nalgebra::Vector3::from(m.field_ut);
        let truth_field = expected.attitude.inverse() * shmfusion_sim::environment::earth_field();
        assert!(
            (field - truth_field).norm() < 1.5,
            "{field} vs {truth_field}"
        );
        assert!(matches!(
            SimSettings::default_for(SensorKind::Imu).scenario,
            SimScenario::Builtin(Scenario::Tilt)
        ));
        let sample = truth_sample(&a, t);
        assert_eq!(sample.header.sample_ns, t);
        assert_eq!(sample.yaw_rad, expected.euler_rad.z);
    }
}

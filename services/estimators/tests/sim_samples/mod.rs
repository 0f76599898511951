//! The simulator's samples as engine samples for the in-process tests, at the simulation's own
//! time (the daemon's conversion, `shmfusion_fusion::samples`, sits above this crate).

use nalgebra::Vector3;
use shm_types::FixKind;
use shmfusion_estimators::engine::{GnssSample, ImuSample, OdometrySample, Sample};
use shmfusion_sim::SensorSample;

/// The engine sample of `measurement` at `t_s`; `None` for the kinds these tests do not feed.
pub fn engine_sample(t_s: f64, measurement: &SensorSample) -> Option<Sample> {
    match measurement {
        SensorSample::Imu(imu) => Some(Sample::Imu(ImuSample {
            t_s,
            specific_force: Vector3::from(imu.specific_force_m_s2),
            angular_rate: Vector3::from(imu.angular_rate_rad_s),
            temperature_c: imu.temperature_c,
        })),
        SensorSample::Gnss(fix) => Some(Sample::Gnss(GnssSample {
            t_s,
            latitude_rad: fix.latitude_rad,
            longitude_rad: fix.longitude_rad,
            height_m: fix.height_m,
            velocity_ned_m_s: Vector3::from(fix.velocity_ned_m_s),
            horizontal_accuracy_m: fix.horizontal_accuracy_m,
            vertical_accuracy_m: fix.vertical_accuracy_m,
            speed_accuracy_m_s: fix.speed_accuracy_m_s,
            has_fix: fix.fix_kind != FixKind::None as u32,
        })),
        SensorSample::Odometry(o) => Some(Sample::Odometry(OdometrySample {
            t_s,
            left_speed_m_s: o.left_speed_m_s,
            right_speed_m_s: o.right_speed_m_s,
            forward_speed_m_s: o.forward_speed_m_s,
            yaw_rate_rad_s: o.yaw_rate_rad_s,
        })),
        _ => None,
    }
}

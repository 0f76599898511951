//! Sensor payloads (shared-memory samples, or records read from a file) as engine samples: the
//! same fields, with the sample time in seconds.

use nalgebra::Vector3;
use shm_types::{
    ClimateSample, FixKind, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample,
};
use shmfusion_estimators::engine::{self as engine, Sample};

/// Nanoseconds to the engine's seconds.
pub fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

pub fn imu(s: &ImuSample) -> Sample {
    Sample::Imu(engine::ImuSample {
        t_s: seconds(s.header.sample_ns),
        specific_force: Vector3::from(s.specific_force_m_s2),
        angular_rate: Vector3::from(s.angular_rate_rad_s),
        temperature_c: s.temperature_c,
    })
}

pub fn magnetometer(s: &MagSample) -> Sample {
    Sample::Magnetometer(engine::MagSample {
        t_s: seconds(s.header.sample_ns),
        field_ut: Vector3::from(s.field_ut),
    })
}

pub fn climate(s: &ClimateSample) -> Sample {
    Sample::Climate(engine::ClimateSample {
        t_s: seconds(s.header.sample_ns),
        temperature_c: s.temperature_c,
        pressure_pa: s.pressure_pa,
        humidity_percent: s.humidity_percent,
    })
}

pub fn range(s: &RangeSample) -> Sample {
    Sample::Ultrasonic(engine::RangeSample {
        t_s: seconds(s.header.sample_ns),
        echo_count: s.echo_count,
        counter_period_s: s.counter_period_s,
        distance_m: s.distance_m,
        valid: s.valid,
    })
}

pub fn gnss(s: &GnssFix) -> Sample {
    Sample::Gnss(engine::GnssSample {
        t_s: seconds(s.header.sample_ns),
        latitude_rad: s.latitude_rad,
        longitude_rad: s.longitude_rad,
        height_m: s.height_m,
        velocity_ned_m_s: Vector3::from(s.velocity_ned_m_s),
        horizontal_accuracy_m: s.horizontal_accuracy_m,
        vertical_accuracy_m: s.vertical_accuracy_m,
        speed_accuracy_m_s: s.speed_accuracy_m_s,
        has_fix: s.fix_kind != FixKind::None as u32,
    })
}

pub fn odometry(s: &OdometrySample) -> Sample {
    Sample::Odometry(engine::OdometrySample {
        t_s: seconds(s.header.sample_ns),
        left_speed_m_s: s.left_speed_m_s,
        right_speed_m_s: s.right_speed_m_s,
        forward_speed_m_s: s.forward_speed_m_s,
        yaw_rate_rad_s: s.yaw_rate_rad_s,
    })
}

/// A sensor payload the engine takes: its conversion to an engine sample, written once per
/// payload so that the daemon's drain loop and replay share it.
pub trait EngineSample {
    fn engine_sample(&self) -> Sample;
}

macro_rules! engine_sample {
    ($($ty:ty => $f:ident),* $(,)?) => {
        $(impl EngineSample for $ty {
            fn engine_sample(&self) -> Sample {
                $f(self)
            }
        })*
    };
}

engine_sample! {
    ImuSample => imu,
    MagSample => magnetometer,
    ClimateSample => climate,
    RangeSample => range,
    GnssFix => gnss,
    OdometrySample => odometry,
}

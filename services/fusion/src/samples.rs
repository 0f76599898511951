//! Sensor payloads (shared-memory samples, or records read from a file) as engine samples: the
//! same fields, with the sample time in seconds.

use nalgebra::Vector3;
use shm_types::{
    with_sensor_sample, ClimateSample, FixKind, GnssFix, ImuSample, MagSample, OdometrySample,
    RangeSample, SensorSample,
};
use shmfusion_estimators::engine::{self as engine, Sample};

/// Nanoseconds to the engine's seconds.
pub fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// A sensor payload the engine takes: its conversion to an engine sample, written once per
/// payload so that the daemon's drain loop and replay share it.
pub trait EngineSample {
    fn engine_sample(&self) -> Sample;
}

/// Whatever its kind.
impl EngineSample for SensorSample {
    fn engine_sample(&self) -> Sample {
        with_sensor_sample!(self, s => s.engine_sample())
    }
}

impl EngineSample for ImuSample {
    fn engine_sample(&self) -> Sample {
        Sample::Imu(engine::ImuSample {
            t_s: seconds(self.header.sample_ns),
            specific_force: Vector3::from(self.specific_force_m_s2),
            angular_rate: Vector3::from(self.angular_rate_rad_s),
            temperature_c: self.temperature_c,
        })
    }
}

impl EngineSample for MagSample {
    fn engine_sample(&self) -> Sample {
        Sample::Magnetometer(engine::MagSample {
            t_s: seconds(self.header.sample_ns),
            field_ut: Vector3::from(self.field_ut),
        })
    }
}

impl EngineSample for ClimateSample {
    fn engine_sample(&self) -> Sample {
        Sample::Climate(engine::ClimateSample {
            t_s: seconds(self.header.sample_ns),
            temperature_c: self.temperature_c,
            pressure_pa: self.pressure_pa,
            humidity_percent: self.humidity_percent,
        })
    }
}

impl EngineSample for RangeSample {
    fn engine_sample(&self) -> Sample {
        Sample::Ultrasonic(engine::RangeSample {
            t_s: seconds(self.header.sample_ns),
            echo_count: self.echo_count,
            counter_period_s: self.counter_period_s,
            distance_m: self.distance_m,
            valid: self.valid,
        })
    }
}

impl EngineSample for GnssFix {
    fn engine_sample(&self) -> Sample {
        Sample::Gnss(engine::GnssSample {
            t_s: seconds(self.header.sample_ns),
            latitude_rad: self.latitude_rad,
            longitude_rad: self.longitude_rad,
            height_m: self.height_m,
            velocity_ned_m_s: Vector3::from(self.velocity_ned_m_s),
            horizontal_accuracy_m: self.horizontal_accuracy_m,
            vertical_accuracy_m: self.vertical_accuracy_m,
            speed_accuracy_m_s: self.speed_accuracy_m_s,
            has_fix: self.fix_kind != FixKind::None as u32,
        })
    }
}

impl EngineSample for OdometrySample {
    fn engine_sample(&self) -> Sample {
        Sample::Odometry(engine::OdometrySample {
            t_s: seconds(self.header.sample_ns),
            left_speed_m_s: self.left_speed_m_s,
            right_speed_m_s: self.right_speed_m_s,
            forward_speed_m_s: self.forward_speed_m_s,
            yaw_rate_rad_s: self.yaw_rate_rad_s,
        })
    }
}

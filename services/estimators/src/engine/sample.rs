//! The engine's inputs: one sample of one sensor, SI units, body FLU / receiver frames, with its
//! time in seconds on the caller's clock (CLOCK_MONOTONIC in the daemon, the file's clock in
//! replay). Only the time base differs between the two; everything after is the same code.

use nalgebra::Vector3;

/// The sensor kinds, in the order of the fused state's status bits: the registry's.
pub use shm_types::SensorKind as Sensor;

/// Specific force (m/s², at rest and level (0, 0, +g)) and angular rate (rad/s), body FLU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    pub t_s: f64,
    pub specific_force: Vector3<f64>,
    pub angular_rate: Vector3<f64>,
    /// Die temperature, °C (NaN when the source has none; not checked).
    pub temperature_c: f64,
}

/// Magnetic field, µT, body FLU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagSample {
    pub t_s: f64,
    pub field_ut: Vector3<f64>,
}

/// Air temperature, pressure and humidity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClimateSample {
    pub t_s: f64,
    pub temperature_c: f64,
    pub pressure_pa: f64,
    pub humidity_percent: f64,
}

/// One ultrasonic time of flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSample {
    pub t_s: f64,
    /// Round-trip counter value, in counter periods.
    pub echo_count: u64,
    pub counter_period_s: f64,
    /// One-way distance with the driver's speed of sound, m.
    pub distance_m: f64,
    /// False when no echo came back.
    pub valid: bool,
}

/// One GNSS fix in the receiver's conventions (WGS-84, NED velocity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssSample {
    pub t_s: f64,
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    pub height_m: f64,
    pub velocity_ned_m_s: Vector3<f64>,
    pub horizontal_accuracy_m: f64,
    pub vertical_accuracy_m: f64,
    pub speed_accuracy_m_s: f64,
    /// Whether the receiver has a position fix at all.
    pub has_fix: bool,
}

/// One reading of a differential-drive robot's wheel encoders, as the driver derived it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometrySample {
    pub t_s: f64,
    /// Left and right wheel rim speeds, m/s.
    pub left_speed_m_s: f64,
    pub right_speed_m_s: f64,
    /// Forward speed of the body, m/s.
    pub forward_speed_m_s: f64,
    /// Yaw rate of the body (counter-clockwise positive), rad/s.
    pub yaw_rate_rad_s: f64,
}

/// A sample of any sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample {
    Imu(ImuSample),
    Magnetometer(MagSample),
    Climate(ClimateSample),
    Ultrasonic(RangeSample),
    Gnss(GnssSample),
    Odometry(OdometrySample),
}

impl Sample {
    pub fn t_s(&self) -> f64 {
        match self {
            Sample::Imu(s) => s.t_s,
            Sample::Magnetometer(s) => s.t_s,
            Sample::Climate(s) => s.t_s,
            Sample::Ultrasonic(s) => s.t_s,
            Sample::Gnss(s) => s.t_s,
            Sample::Odometry(s) => s.t_s,
        }
    }

    pub fn sensor(&self) -> Sensor {
        match self {
            Sample::Imu(_) => Sensor::Imu,
            Sample::Magnetometer(_) => Sensor::Magnetometer,
            Sample::Climate(_) => Sensor::Climate,
            Sample::Ultrasonic(_) => Sensor::Ultrasonic,
            Sample::Gnss(_) => Sensor::Gnss,
            Sample::Odometry(_) => Sensor::Odometry,
        }
    }
}

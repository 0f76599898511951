use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::Header;

/// One inertial measurement, in the body frame (FLU).
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/ImuSample")]
pub struct ImuSample {
    pub header: Header,
    /// Specific force (what an accelerometer measures: acceleration minus gravity), m/s².
    /// At rest and level: (0, 0, +g).
    pub specific_force_m_s2: [f64; 3],
    /// Angular rate of the body against inertial space, rad/s.
    pub angular_rate_rad_s: [f64; 3],
    /// Sensor die temperature, °C.
    pub temperature_c: f64,
}

/// One magnetometer measurement, in the body frame (FLU), µT.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/MagSample")]
pub struct MagSample {
    pub header: Header,
    pub field_ut: [f64; 3],
}

/// Air temperature, pressure and humidity: the inputs of the speed-of-sound model.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/ClimateSample")]
pub struct ClimateSample {
    pub header: Header,
    pub temperature_c: f64,
    pub pressure_pa: f64,
    /// Relative humidity, % (0–100).
    pub humidity_percent: f64,
}

/// One ultrasonic time-of-flight range.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/RangeSample")]
pub struct RangeSample {
    pub header: Header,
    /// Counter value between emission and echo (round trip), in counter periods.
    pub echo_count: u64,
    /// Period of the echo counter, s (1 µs on the dissertation's device).
    pub counter_period_s: f64,
    /// Speed of sound used to turn the echo time into `distance_m`, m/s.
    pub speed_of_sound_m_s: f64,
    /// One-way distance to the target, m. Meaningless when `valid` is false.
    pub distance_m: f64,
    /// False when no echo came back or the range is outside the sensor's limits.
    pub valid: bool,
    pub reserved: [u8; 7],
}

/// How good a GNSS fix is.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixKind {
    None = 0,
    Fix2d = 1,
    Fix3d = 2,
    Differential = 3,
    RtkFloat = 4,
    RtkFixed = 5,
}

impl FixKind {
    pub const ALL: [FixKind; 6] = [
        FixKind::None,
        FixKind::Fix2d,
        FixKind::Fix3d,
        FixKind::Differential,
        FixKind::RtkFloat,
        FixKind::RtkFixed,
    ];

    /// The kind of a number, `None` for one that is no kind.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u32 == code)
    }

    /// Its name in logs and tables: `none`, `2d`, `3d`, `differential`, `rtk_float`, `rtk_fixed`.
    pub const fn name(self) -> &'static str {
        match self {
            FixKind::None => "none",
            FixKind::Fix2d => "2d",
            FixKind::Fix3d => "3d",
            FixKind::Differential => "differential",
            FixKind::RtkFloat => "rtk_float",
            FixKind::RtkFixed => "rtk_fixed",
        }
    }
}

/// One GNSS fix, in the receiver's conventions (WGS-84, NED velocity).
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/GnssFix")]
pub struct GnssFix {
    pub header: Header,
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub height_m: f64,
    /// Velocity north, east, down, m/s.
    pub velocity_ned_m_s: [f64; 3],
    /// One-sigma horizontal position accuracy, m.
    pub horizontal_accuracy_m: f64,
    /// One-sigma vertical position accuracy, m.
    pub vertical_accuracy_m: f64,
    /// One-sigma speed accuracy, m/s.
    pub speed_accuracy_m_s: f64,
    /// A [`FixKind`] as its number.
    pub fix_kind: u32,
    pub satellites: u32,
}

/// One reading of the drive wheels' encoders of a differential-drive robot (dissertation
/// §1.2.3), with what the driver derives from it with its wheel radius and track.
///
/// Counts are cumulative since the driver started (signed: a wheel turning backwards counts
/// down), so a lost sample loses no distance; the speeds are over the interval since the
/// driver's previous reading.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/OdometrySample")]
pub struct OdometrySample {
    pub header: Header,
    /// Left and right encoder counts.
    pub left_ticks: i64,
    pub right_ticks: i64,
    /// Left and right wheel (rim) speeds, m/s.
    pub left_speed_m_s: f64,
    pub right_speed_m_s: f64,
    /// Forward speed of the body midway between the wheels, (left + right)/2, m/s.
    pub forward_speed_m_s: f64,
    /// Yaw rate of the body, (right − left)/track, rad/s (counter-clockwise positive).
    pub yaw_rate_rad_s: f64,
}

//! Records of the sensor channels. They keep every measured value as it was published (a
//! replay of the log gives back the same samples), with names where the payload has numbers.

use schemars::JsonSchema;
use serde::Serialize;
use shm_types::{
    ClimateSample, FixKind, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample,
};

use shm_types::SensorPayload;

use crate::header::{HeaderRecord, UnixClock};
use crate::number::{readings3, Reading};

/// A sensor payload as the logger and the live view show it: its record type (JSON, with the
/// schema the topic advertises).
pub trait SensorRecord: SensorPayload {
    type Record: Serialize + JsonSchema;
    fn record(&self, clock: &UnixClock) -> Self::Record;
}

macro_rules! sensor_records {
    ($($ty:ty => $record:ident),* $(,)?) => {
        $(impl SensorRecord for $ty {
            type Record = $record;
            fn record(&self, clock: &UnixClock) -> $record {
                $record::new(self, clock)
            }
        })*
    };
}

sensor_records! {
    ImuSample => ImuRecord,
    MagSample => MagRecord,
    ClimateSample => ClimateRecord,
    RangeSample => RangeRecord,
    GnssFix => GnssRecord,
    OdometrySample => OdometryRecord,
}

/// One inertial measurement in the body frame: x forward, y left, z up.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.ImuSample")]
pub struct ImuRecord {
    pub header: HeaderRecord,
    /// Specific force (what an accelerometer measures: acceleration minus gravity), x, y, z in
    /// m/s². At rest and level it reads (0, 0, +9.8).
    pub specific_force_m_s2: [Reading; 3],
    /// Angular rate of the body, x, y, z in rad/s.
    pub angular_rate_rad_s: [Reading; 3],
    /// The sensor's own temperature, °C (null when the sensor reports none).
    pub temperature_c: Reading,
}

impl ImuRecord {
    pub fn new(s: &ImuSample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            specific_force_m_s2: readings3(s.specific_force_m_s2),
            angular_rate_rad_s: readings3(s.angular_rate_rad_s),
            temperature_c: Reading(s.temperature_c),
        }
    }
}

/// One magnetometer measurement in the body frame (x forward, y left, z up).
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.MagSample")]
pub struct MagRecord {
    pub header: HeaderRecord,
    /// Magnetic field, x, y, z in microtesla.
    pub field_ut: [Reading; 3],
}

impl MagRecord {
    pub fn new(s: &MagSample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            field_ut: readings3(s.field_ut),
        }
    }
}

/// Air temperature, pressure and humidity, from which the speed of sound is worked out.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.ClimateSample")]
pub struct ClimateRecord {
    pub header: HeaderRecord,
    /// Air temperature, °C.
    pub temperature_c: Reading,
    /// Air pressure, Pa.
    pub pressure_pa: Reading,
    /// Relative humidity, percent (0 to 100).
    pub humidity_percent: Reading,
}

impl ClimateRecord {
    pub fn new(s: &ClimateSample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            temperature_c: Reading(s.temperature_c),
            pressure_pa: Reading(s.pressure_pa),
            humidity_percent: Reading(s.humidity_percent),
        }
    }
}

/// One ultrasonic time-of-flight range.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.RangeSample")]
pub struct RangeRecord {
    pub header: HeaderRecord,
    /// Counter ticks between sending the pulse and hearing its echo (the round trip).
    pub echo_count: u64,
    /// Length of one counter tick, s (1 µs on the dissertation's device).
    pub counter_period_s: Reading,
    /// Speed of sound used to turn the echo time into a distance, m/s.
    pub speed_of_sound_m_s: Reading,
    /// One-way distance to the target, m; 0 when `valid` is false.
    pub distance_m: Reading,
    /// False when no echo came back or the distance is outside what the sensor can measure.
    pub valid: bool,
}

impl RangeRecord {
    pub fn new(s: &RangeSample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            echo_count: s.echo_count,
            counter_period_s: Reading(s.counter_period_s),
            speed_of_sound_m_s: Reading(s.speed_of_sound_m_s),
            distance_m: Reading(s.distance_m),
            valid: s.valid,
        }
    }
}

/// The quality of a GNSS fix, by name.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FixName {
    /// No position (an outage): the position fields are 0 and mean nothing.
    None,
    /// A horizontal position only.
    #[serde(rename = "2d")]
    Fix2d,
    /// A full position.
    #[serde(rename = "3d")]
    Fix3d,
    /// A position corrected by a reference station.
    Differential,
    /// Real-time kinematic, ambiguities not yet resolved.
    RtkFloat,
    /// Real-time kinematic, ambiguities resolved (centimetres).
    RtkFixed,
    /// A number that is no known kind (a corrupt sample); `fix_kind_code` has it.
    Unknown,
}

impl FixName {
    pub fn of(code: u32) -> Self {
        match FixKind::from_code(code) {
            Some(FixKind::None) => FixName::None,
            Some(FixKind::Fix2d) => FixName::Fix2d,
            Some(FixKind::Fix3d) => FixName::Fix3d,
            Some(FixKind::Differential) => FixName::Differential,
            Some(FixKind::RtkFloat) => FixName::RtkFloat,
            Some(FixKind::RtkFixed) => FixName::RtkFixed,
            None => FixName::Unknown,
        }
    }
}

/// One GNSS fix in the receiver's own conventions: WGS-84 latitude and longitude in radians,
/// height above the ellipsoid, velocity north-east-down. (The same fix in degrees, for maps, is
/// on the `…/fix` topic as a foxglove.LocationFix.)
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.GnssFix")]
pub struct GnssRecord {
    pub header: HeaderRecord,
    /// WGS-84 latitude, rad (north positive).
    pub latitude_rad: Reading,
    /// WGS-84 longitude, rad (east positive).
    pub longitude_rad: Reading,
    /// Height above the WGS-84 ellipsoid, m.
    pub height_m: Reading,
    /// Velocity north, east, down, m/s.
    pub velocity_ned_m_s: [Reading; 3],
    /// One-sigma horizontal position accuracy, m.
    pub horizontal_accuracy_m: Reading,
    /// One-sigma vertical position accuracy, m.
    pub vertical_accuracy_m: Reading,
    /// One-sigma speed accuracy, m/s.
    pub speed_accuracy_m_s: Reading,
    /// The fix's quality by name.
    pub fix_kind: FixName,
    /// The same as its number: 0 none, 1 2d, 2 3d, 3 differential, 4 rtk_float, 5 rtk_fixed.
    pub fix_kind_code: u32,
    /// Satellites used in the fix.
    pub satellites: u32,
}

impl GnssRecord {
    pub fn new(s: &GnssFix, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            latitude_rad: Reading(s.latitude_rad),
            longitude_rad: Reading(s.longitude_rad),
            height_m: Reading(s.height_m),
            velocity_ned_m_s: readings3(s.velocity_ned_m_s),
            horizontal_accuracy_m: Reading(s.horizontal_accuracy_m),
            vertical_accuracy_m: Reading(s.vertical_accuracy_m),
            speed_accuracy_m_s: Reading(s.speed_accuracy_m_s),
            fix_kind: FixName::of(s.fix_kind),
            fix_kind_code: s.fix_kind,
            satellites: s.satellites,
        }
    }
}

/// One reading of the drive wheels' encoders (counts since the driver started) with the speeds
/// the driver derived from them with its wheel radius and track.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.OdometrySample")]
pub struct OdometryRecord {
    pub header: HeaderRecord,
    /// Left and right encoder counts (signed: a wheel turning backwards counts down).
    pub left_ticks: i64,
    pub right_ticks: i64,
    /// Left and right wheel rim speeds, m/s.
    pub left_speed_m_s: Reading,
    pub right_speed_m_s: Reading,
    /// Forward speed of the body, m/s.
    pub forward_speed_m_s: Reading,
    /// Yaw rate of the body, rad/s, counter-clockwise positive.
    pub yaw_rate_rad_s: Reading,
}

impl OdometryRecord {
    pub fn new(s: &OdometrySample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            left_ticks: s.left_ticks,
            right_ticks: s.right_ticks,
            left_speed_m_s: Reading(s.left_speed_m_s),
            right_speed_m_s: Reading(s.right_speed_m_s),
            forward_speed_m_s: Reading(s.forward_speed_m_s),
            yaw_rate_rad_s: Reading(s.yaw_rate_rad_s),
        }
    }
}

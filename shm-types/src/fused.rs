use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{FixedName, Header, SensorKind};

/// Number of states whose variance a fused state carries: attitude (roll, pitch, yaw), velocity
/// (3), position (3), gyro bias (3), accelerometer bias (3). An estimator that does not estimate
/// a state leaves its variance negative (-1), meaning "not estimated".
pub const COVARIANCE_STATES: usize = 15;

/// Set in [`FusedState::status`] when the estimator detected divergence and reset itself.
pub const STATUS_DIVERGED_RESET: u32 = 1 << 31;

/// Set in [`FusedState::status`] when the IMU was silent for longer than the estimator can
/// integrate across (the sensor or the fusion daemon was held up) and it started afresh from
/// the samples after the gap: a gap, not a divergence.
pub const STATUS_RESTARTED_AFTER_GAP: u32 = 1 << 30;

/// Status bits of one sensor kind in [`FusedState::status`]. Each kind has three bits, at
/// `3 * SensorKind`: used (it went into this estimate), stale (nothing new within its
/// deadline) and rejected (an input of it failed the checks or a pre-filter since the
/// estimator's previous state, or was refused on the bus).
pub mod sensor_status {
    use super::SensorKind;

    pub const USED: u32 = 0b001;
    pub const STALE: u32 = 0b010;
    pub const REJECTED: u32 = 0b100;

    /// The bit mask of `flag` (one of [`USED`], [`STALE`], [`REJECTED`]) for `sensor`.
    pub const fn bit(sensor: SensorKind, flag: u32) -> u32 {
        flag << (3 * sensor as u32)
    }
}

/// The fused estimate of one estimator at one fusion tick.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/FusedState")]
pub struct FusedState {
    /// `sample_ns` is the time the estimate refers to: the estimator's tick (tick k of an
    /// estimator of rate r at the daemon's start + k/r), with every sample up to it used.
    pub header: Header,
    /// Which estimator produced this state (its name in the configuration).
    pub estimator: FixedName,
    /// The estimator's tick number, counted from 0 at the daemon's start at its own rate.
    pub tick: u64,
    /// Sensor status bits ([`sensor_status`]) and [`STATUS_DIVERGED_RESET`].
    pub status: u32,
    pub reserved: u32,
    /// `sample_ns` of the newest IMU sample the estimate holds (0: none yet): where the
    /// latency from a measurement to an estimate, and on to a command, is counted from.
    pub imu_sample_ns: u64,
    /// Attitude, body to navigation frame, unit quaternion (w, x, y, z).
    pub attitude_wxyz: [f64; 4],
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    /// Body angular rate (bias-corrected where the estimator knows the bias), rad/s, body frame.
    pub angular_rate_rad_s: [f64; 3],
    /// Acceleration of the body, gravity removed, navigation frame, m/s².
    pub acceleration_m_s2: [f64; 3],
    /// Velocity, navigation frame, m/s.
    pub velocity_m_s: [f64; 3],
    /// Position from the start point, navigation frame, m.
    pub position_m: [f64; 3],
    /// Variances, in the order of [`COVARIANCE_STATES`]; negative = not estimated.
    pub covariance_diagonal: [f64; COVARIANCE_STATES],
}

/// What the controller stub commands after reading a fused state.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/ControllerCommand")]
pub struct ControllerCommand {
    pub header: Header,
    /// Sequence number of the fused state the command was computed from.
    pub state_seq: u64,
    /// That state's [`FusedState::imu_sample_ns`]: the IMU sample this command answers (0: no
    /// state, or one without an IMU sample).
    pub imu_sample_ns: u64,
    /// Age of that state when the controller acted on it: its `sample_ns` to the controller's
    /// tick, ns.
    pub state_age_ns: u64,
    /// Commanded body angular rate, rad/s (a level-and-heading hold).
    pub body_rate_cmd_rad_s: [f64; 3],
    /// Commanded forward speed, m/s.
    pub forward_speed_cmd_m_s: f64,
    /// Whether the state was usable (not stale, finite); if false the command is a stop.
    pub state_valid: bool,
    pub reserved: [u8; 7],
}

#[allow(dead_code)]
const _STATUS_FITS: () = assert!(3 * (SensorKind::Gnss as u32 + 1) <= 31);

//! Records of what the pipeline computes: fused states, commands, and the simulated truth.

use schemars::JsonSchema;
use serde::Serialize;
use shm_types::{
    sensor_status, ControllerCommand, FusedState, SensorKind, TruthSample, COVARIANCE_STATES,
    STATUS_DIVERGED_RESET, STATUS_RESTARTED_AFTER_GAP,
};

use crate::header::{HeaderRecord, UnixClock};
use crate::number::{readings3, Reading};

/// The names of the bits set in a fused state's `status`: `{sensor}_used`, `{sensor}_stale`,
/// `{sensor}_rejected`, `diverged_reset`, `restarted_after_gap`, and `bit_N` for any other.
pub fn status_flags(status: u32) -> Vec<String> {
    let mut flags = Vec::new();
    let mut known = 0u32;
    for sensor in SensorKind::ALL {
        let name = sensor.name();
        for (flag, what) in [
            (sensor_status::USED, "used"),
            (sensor_status::STALE, "stale"),
            (sensor_status::REJECTED, "rejected"),
        ] {
            let bit = sensor_status::bit(sensor, flag);
            known |= bit;
            if status & bit != 0 {
                flags.push(format!("{name}_{what}"));
            }
        }
    }
    for (bit, name) in [
        (STATUS_DIVERGED_RESET, "diverged_reset"),
        (STATUS_RESTARTED_AFTER_GAP, "restarted_after_gap"),
    ] {
        known |= bit;
        if status & bit != 0 {
            flags.push(name.to_string());
        }
    }
    for n in 0..32 {
        if status & !known & (1 << n) != 0 {
            flags.push(format!("bit_{n}"));
        }
    }
    flags
}

/// The estimate of one estimator at one of its ticks. The navigation frame is east-north-up
/// from the start point; the body frame x forward, y left, z up.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.FusedState")]
pub struct FusedRecord {
    /// `sample_ns` is the instant the estimate refers to: the estimator's tick, with every
    /// sample up to it used.
    pub header: HeaderRecord,
    /// The estimator's name in the configuration.
    pub estimator: String,
    /// The estimator's tick number, from 0 at the fusion process's start.
    pub tick: u64,
    /// Status bits as one number (see `status_flags` for their names).
    pub status: u32,
    /// The names of the bits set in `status`: per sensor `{sensor}_used` (it went into this
    /// estimate), `{sensor}_stale` (nothing new from it in time) and `{sensor}_rejected` (an
    /// input of it failed the checks since the previous state); `diverged_reset` (the
    /// estimator diverged and started again) and `restarted_after_gap` (the IMU was silent
    /// too long, and the estimator started again after the gap).
    pub status_flags: Vec<String>,
    /// `sample_ns` of the newest IMU sample in the estimate; null before the first one.
    pub imu_sample_ns: Option<u64>,
    /// Attitude, body to navigation frame, unit quaternion w, x, y, z.
    pub attitude_wxyz: [Reading; 4],
    /// Roll (rotation about x; positive: right side down), rad.
    pub roll_rad: Reading,
    /// Pitch (rotation about y; positive: nose down), rad.
    pub pitch_rad: Reading,
    /// Yaw (rotation about z; positive: nose to the left, 0 facing east), rad.
    pub yaw_rad: Reading,
    /// Body angular rate, x, y, z in rad/s (less the gyro bias where the estimator knows it).
    pub angular_rate_rad_s: [Reading; 3],
    /// Acceleration with gravity removed, east, north, up in m/s².
    pub acceleration_m_s2: [Reading; 3],
    /// Velocity east, north, up in m/s; absent when the estimator does not estimate it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_m_s: Option<[Reading; 3]>,
    /// Position from the start point, east, north, up in m; absent when the estimator does not
    /// estimate it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[Reading; 3]>,
    /// Variances of the estimate, in this order: roll, pitch, yaw (rad²); velocity east,
    /// north, up (m²/s²); position east, north, up (m²); gyro bias x, y, z ((rad/s)²);
    /// accelerometer bias x, y, z ((m/s²)²). null: that state is not estimated.
    pub covariance_diagonal: [Option<Reading>; COVARIANCE_STATES],
}

impl FusedRecord {
    pub fn new(s: &FusedState, clock: &UnixClock) -> Self {
        let c = &s.covariance_diagonal;
        // The estimators mark a state they do not estimate with a negative variance.
        let estimated = |range: std::ops::Range<usize>| c[range].iter().all(|v| *v >= 0.0);
        Self {
            header: HeaderRecord::new(&s.header, clock),
            estimator: s.estimator.as_str().to_string(),
            tick: s.tick,
            status: s.status,
            status_flags: status_flags(s.status),
            imu_sample_ns: (s.imu_sample_ns != 0).then_some(s.imu_sample_ns),
            attitude_wxyz: s.attitude_wxyz.map(Reading),
            roll_rad: Reading(s.roll_rad),
            pitch_rad: Reading(s.pitch_rad),
            yaw_rad: Reading(s.yaw_rad),
            angular_rate_rad_s: readings3(s.angular_rate_rad_s),
            acceleration_m_s2: readings3(s.acceleration_m_s2),
            velocity_m_s: estimated(3..6).then(|| readings3(s.velocity_m_s)),
            position_m: estimated(6..9).then(|| readings3(s.position_m)),
            // NaN compares false too: a NaN variance is written as null like a negative one.
            covariance_diagonal: c.map(|v| (v >= 0.0).then_some(Reading(v))),
        }
    }
}

/// What the controller commanded after reading a fused state.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.ControllerCommand")]
pub struct CommandRecord {
    pub header: HeaderRecord,
    /// Sample number of the fused state the command was computed from.
    pub state_seq: u64,
    /// That state's `imu_sample_ns`: the IMU sample this command answers; null when there was
    /// no state, or one without an IMU sample.
    pub imu_sample_ns: Option<u64>,
    /// Age of that state when the controller acted on it, ns.
    pub state_age_ns: u64,
    /// Commanded body angular rate, x, y, z in rad/s (holding level and heading).
    pub body_rate_cmd_rad_s: [Reading; 3],
    /// Commanded forward speed, m/s.
    pub forward_speed_cmd_m_s: Reading,
    /// Whether the state was usable (fresh and finite); when false the command is a stop.
    pub state_valid: bool,
}

impl CommandRecord {
    pub fn new(s: &ControllerCommand, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            state_seq: s.state_seq,
            imu_sample_ns: (s.imu_sample_ns != 0).then_some(s.imu_sample_ns),
            state_age_ns: s.state_age_ns,
            body_rate_cmd_rad_s: readings3(s.body_rate_cmd_rad_s),
            forward_speed_cmd_m_s: Reading(s.forward_speed_cmd_m_s),
            state_valid: s.state_valid,
        }
    }
}

/// The simulated body's true state at the instant of an IMU sample (the same `sample_ns`):
/// what the estimates are scored against. Frames as in the fused state.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.TruthSample")]
pub struct TruthRecord {
    pub header: HeaderRecord,
    /// Attitude, body to navigation frame, unit quaternion w, x, y, z.
    pub attitude_wxyz: [Reading; 4],
    /// Roll, rad (positive: right side down).
    pub roll_rad: Reading,
    /// Pitch, rad (positive: nose down).
    pub pitch_rad: Reading,
    /// Yaw, rad (positive: nose to the left, 0 facing east).
    pub yaw_rad: Reading,
    /// Body angular rate, x, y, z in rad/s.
    pub angular_rate_rad_s: [Reading; 3],
    /// Specific force (what an ideal accelerometer reads), body x, y, z in m/s².
    pub specific_force_m_s2: [Reading; 3],
    /// Acceleration with gravity removed, east, north, up in m/s².
    pub acceleration_m_s2: [Reading; 3],
    /// Velocity east, north, up in m/s.
    pub velocity_m_s: [Reading; 3],
    /// Position from the start point, east, north, up in m.
    pub position_m: [Reading; 3],
}

impl TruthRecord {
    pub fn new(s: &TruthSample, clock: &UnixClock) -> Self {
        Self {
            header: HeaderRecord::new(&s.header, clock),
            attitude_wxyz: s.attitude_wxyz.map(Reading),
            roll_rad: Reading(s.roll_rad),
            pitch_rad: Reading(s.pitch_rad),
            yaw_rad: Reading(s.yaw_rad),
            angular_rate_rad_s: readings3(s.angular_rate_rad_s),
            specific_force_m_s2: readings3(s.specific_force_m_s2),
            acceleration_m_s2: readings3(s.acceleration_m_s2),
            velocity_m_s: readings3(s.velocity_m_s),
            position_m: readings3(s.position_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_bits_have_names() {
        let status = sensor_status::bit(SensorKind::Imu, sensor_status::USED)
            | sensor_status::bit(SensorKind::Gnss, sensor_status::STALE)
            | STATUS_DIVERGED_RESET
            | (1 << 20);
        assert_eq!(
            status_flags(status),
            ["imu_used", "gnss_stale", "diverged_reset", "bit_20"]
        );
    }

    #[test]
    fn states_an_estimator_does_not_estimate_are_absent_or_null() {
        let mut state = FusedState {
            covariance_diagonal: [-1.0; COVARIANCE_STATES],
            ..FusedState::default()
        };
        state.covariance_diagonal[..3].copy_from_slice(&[0.1, 0.1, 0.2]);
        let json = serde_json::to_value(FusedRecord::new(
            &state,
            &UnixClock {
                unix_minus_monotonic_ns: 5,
            },
        ))
        .unwrap();
        assert!(json.get("velocity_m_s").is_none() && json.get("position_m").is_none());
        assert_eq!(json["covariance_diagonal"][2], 0.2);
        assert!(json["covariance_diagonal"][3].is_null());
        assert!(json["imu_sample_ns"].is_null());
        assert_eq!(json["header"]["sample_unix_ns"], 5);
        assert!(json.get("reserved").is_none());
    }
}

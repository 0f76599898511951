//! Foxglove's well-known messages made from shmfusion's payloads, so that Foxglove's 3D, Map and
//! Log panels show the pipeline without knowing shmfusion's own schemas. The messages are the
//! `foxglove` crate's types (protobuf, with the schemas the crate ships).

use foxglove::messages::location_fix::PositionCovarianceType;
use foxglove::messages::log::Level;
use foxglove::messages::{
    FrameTransform, LocationFix, Log, Pose, PoseInFrame, Quaternion, Timestamp, Vector3,
};
use shm_types::{FixKind, FusedState, GnssFix, LogLevel, LogLine, TruthSample};

/// The fixed frame every pose is in: the navigation frame (east-north-up from the start point).
pub const WORLD_FRAME: &str = "world";

/// The body frame of an estimator's estimate (`base_link_{estimator}`), or of the truth
/// (`base_link_truth`).
pub fn body_frame(owner: &str) -> String {
    format!("base_link_{owner}")
}

/// A Unix time in ns as a Foxglove timestamp (saturating past 2106).
pub fn timestamp(unix_ns: u64) -> Timestamp {
    let sec = (unix_ns / 1_000_000_000).min(u32::MAX as u64) as u32;
    Timestamp::new(sec, (unix_ns % 1_000_000_000) as u32)
}

/// A non-finite number as 0: Foxglove's messages have no "unknown", and a NaN would make the
/// 3D panel drop the whole transform.
fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: finite(v[0]),
        y: finite(v[1]),
        z: finite(v[2]),
    }
}

/// The body-to-navigation quaternion (w, x, y, z), or the identity when it is not finite.
fn rotation(wxyz: [f64; 4]) -> Quaternion {
    if wxyz.iter().all(|x| x.is_finite()) {
        Quaternion {
            x: wxyz[1],
            y: wxyz[2],
            z: wxyz[3],
            w: wxyz[0],
        }
    } else {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// A pose: position (0 where not estimated) and attitude.
fn pose(position_m: Option<[f64; 3]>, attitude_wxyz: [f64; 4]) -> Pose {
    Pose {
        position: Some(vector(position_m.unwrap_or([0.0; 3]))),
        orientation: Some(rotation(attitude_wxyz)),
    }
}

/// An estimate's position, if the estimator estimates it (a negative variance says it does not).
fn estimated_position(s: &FusedState) -> Option<[f64; 3]> {
    s.covariance_diagonal[6..9]
        .iter()
        .all(|v| *v >= 0.0)
        .then_some(s.position_m)
}

/// `world` → `base_link_{estimator}` at the estimate's time.
pub fn fused_transform(s: &FusedState, unix_ns: u64) -> FrameTransform {
    let p = pose(estimated_position(s), s.attitude_wxyz);
    FrameTransform {
        timestamp: Some(timestamp(unix_ns)),
        parent_frame_id: WORLD_FRAME.to_string(),
        child_frame_id: body_frame(s.estimator.as_str()),
        translation: p.position,
        rotation: p.orientation,
    }
}

/// The estimate as a pose in `world`.
pub fn fused_pose(s: &FusedState, unix_ns: u64) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp(unix_ns)),
        frame_id: WORLD_FRAME.to_string(),
        pose: Some(pose(estimated_position(s), s.attitude_wxyz)),
    }
}

/// `world` → `base_link_truth`: the simulated body, to compare the estimates with.
pub fn truth_transform(s: &TruthSample, unix_ns: u64) -> FrameTransform {
    let p = pose(Some(s.position_m), s.attitude_wxyz);
    FrameTransform {
        timestamp: Some(timestamp(unix_ns)),
        parent_frame_id: WORLD_FRAME.to_string(),
        child_frame_id: body_frame("truth"),
        translation: p.position,
        rotation: p.orientation,
    }
}

/// A GNSS fix in degrees with its east-north-up position covariance (diagonal, from the
/// one-sigma accuracies); `None` for no fix (an outage) or a fix that is not finite.
pub fn location_fix(s: &GnssFix, unix_ns: u64, frame: &str) -> Option<LocationFix> {
    let position_known = matches!(FixKind::from_code(s.fix_kind), Some(k) if k != FixKind::None);
    if !position_known
        || ![s.latitude_rad, s.longitude_rad, s.height_m]
            .iter()
            .all(|x| x.is_finite())
    {
        return None;
    }
    let h = s.horizontal_accuracy_m;
    let v = s.vertical_accuracy_m;
    let (covariance, kind) = if h.is_finite() && v.is_finite() {
        (
            vec![h * h, 0.0, 0.0, 0.0, h * h, 0.0, 0.0, 0.0, v * v],
            PositionCovarianceType::DiagonalKnown,
        )
    } else {
        (vec![0.0; 9], PositionCovarianceType::Unknown)
    };
    let [n, e, d] = s.velocity_ned_m_s;
    Some(LocationFix {
        timestamp: Some(timestamp(unix_ns)),
        frame_id: frame.to_string(),
        latitude: s.latitude_rad.to_degrees(),
        longitude: s.longitude_rad.to_degrees(),
        altitude: s.height_m,
        position_covariance: covariance,
        position_covariance_type: kind as i32,
        velocity: [n, e, d]
            .iter()
            .all(|x| x.is_finite())
            .then_some(Vector3 { x: e, y: n, z: -d }),
        ..Default::default()
    })
}

/// A relayed log line.
pub fn log(line: &LogLine, unix_ns: u64) -> Log {
    let level = match LogLevel::from_code(line.level) {
        Some(LogLevel::Trace | LogLevel::Debug) => Level::Debug,
        Some(LogLevel::Info) => Level::Info,
        Some(LogLevel::Warn) => Level::Warning,
        Some(LogLevel::Error) => Level::Error,
        None => Level::Unknown,
    };
    Log {
        timestamp: Some(timestamp(unix_ns)),
        level: level as i32,
        message: line.message().to_string(),
        name: line.process.as_str().to_string(),
        file: line.file().to_string(),
        line: line.line,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::FixedName;

    #[test]
    fn a_fix_is_in_degrees_with_an_enu_covariance_and_an_outage_is_no_fix() {
        let fix = GnssFix {
            latitude_rad: 50.45_f64.to_radians(),
            longitude_rad: 30.52_f64.to_radians(),
            height_m: 170.0,
            velocity_ned_m_s: [1.0, 2.0, 0.5],
            horizontal_accuracy_m: 2.0,
            vertical_accuracy_m: 3.0,
            fix_kind: FixKind::Fix3d as u32,
            ..Default::default()
        };
        let m = location_fix(&fix, 1_700_000_000_123_456_789, "gnss").unwrap();
        assert!((m.latitude - 50.45).abs() < 1e-12 && (m.longitude - 30.52).abs() < 1e-12);
        assert_eq!(m.position_covariance[0], 4.0);
        assert_eq!(m.position_covariance[8], 9.0);
        let v = m.velocity.unwrap();
        assert_eq!((v.x, v.y, v.z), (2.0, 1.0, -0.5));
        assert_eq!(
            m.timestamp,
            Some(Timestamp::new(1_700_000_000, 123_456_789))
        );
        let outage = GnssFix {
            fix_kind: FixKind::None as u32,
            ..fix
        };
        assert!(location_fix(&outage, 0, "gnss").is_none());
    }

    #[test]
    fn an_estimate_is_a_transform_from_world_to_its_body_frame() {
        let mut s = FusedState {
            estimator: FixedName::new("lns"),
            attitude_wxyz: [0.5, 0.5, 0.5, 0.5],
            position_m: [1.0, 2.0, 3.0],
            ..Default::default()
        };
        let t = fused_transform(&s, 0);
        assert_eq!(
            (t.parent_frame_id.as_str(), t.child_frame_id.as_str()),
            ("world", "base_link_lns")
        );
        assert_eq!(t.translation.unwrap().y, 2.0);
        // Not estimated: at the origin.
        s.covariance_diagonal = [-1.0; 15];
        assert_eq!(fused_pose(&s, 0).pose.unwrap().position.unwrap().y, 0.0);
    }
}

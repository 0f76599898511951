//! Payloads shared by every shmfusion process through iceoryx2 shared memory.
//!
//! Everything here is `#[repr(C)]` and [`ZeroCopySend`](iceoryx2::prelude::ZeroCopySend): a sample
//! is written once by its publisher straight into shared memory and read in place by every
//! subscriber. There is no logic in this crate, only layouts, names and constants, so that every
//! process that links it agrees on the bytes.
//!
//! # Units
//! SI in every field: m/s², rad/s, µT, Pa, °C, m, m/s, s. Angles are radians; degrees appear only at
//! the human edge (tables, CSV output for people). Field names carry the unit where it is not obvious.
//!
//! # Time
//! Every payload starts with a [`Header`]: a per-publisher sequence number and two
//! `CLOCK_MONOTONIC` times in nanoseconds, the time the measurement was taken (`sample_ns`) and the
//! time it was handed to iceoryx2 (`publish_ns`).
//!
//! # Frames
//! These two frames hold in every process, payload and log of shmfusion:
//!
//! * **Body frame B: FLU** — x forward, y left, z up, fixed to the robot (ROS REP-103). At rest and
//!   level an accelerometer measures the specific force `f = (0, 0, +g)`.
//! * **Navigation frame N: ENU** — x east, y north, z up, a local tangent plane fixed at the start
//!   point. Velocities and positions in fused states are in N.
//!
//! Attitude is the rotation from B to N, as a unit quaternion `(w, x, y, z)` and as intrinsic Z-Y-X
//! Euler angles: yaw ψ about z, then pitch θ about the new y, then roll φ about the new x.
//! Positive yaw turns the nose to the left (counter-clockwise seen from above), positive pitch
//! puts the nose **down**, positive roll puts the right side down.
//!
//! GNSS fixes keep the receiver's own conventions, because that is what receivers report: WGS-84
//! latitude and longitude (rad), ellipsoidal height (m) and velocity in north-east-down order.
//! The fusion daemon converts them into N.
//!
//! ## The dissertation's angles and axes
//! The dissertation (2018, §6.5, eq. 6.17) uses a body frame with x lateral (right), y forward and
//! z up, heading α about z (counter-clockwise positive), pitch β about x (nose up positive) and
//! roll χ about the forward axis y (at rest `a_x = −g·sin χ`). Onto the frames above:
//!
//! | dissertation | shmfusion |
//! |---|---|
//! | x (right) | −y |
//! | y (forward) | x |
//! | z (up) | z |
//! | α heading | ψ = α |
//! | β pitch | θ = −β |
//! | χ roll | φ = χ |
//!
//! # Service names and layout version
//! Every service is named `{prefix}/v{LAYOUT_VERSION}/{channel}/{process}`, for instance
//! `shmfusion/v3/imu/imu`. [`LAYOUT_VERSION`] changes whenever any layout here changes, and the
//! iceoryx2 type names carry it as well, so a process built from another layout finds either no
//! service or a type mismatch; the runtime turns both into a clear refusal.

mod channel;
mod fixed_name;
mod fused;
mod header;
mod health;
mod log_line;
mod registry;
pub mod rules;
mod sensors;
mod truth;

pub use channel::{service_name, Channel, Payload, PublishedChannel, LAYOUT_VERSION};
pub use fixed_name::FixedName;
pub use fused::{
    sensor_status, ControllerCommand, FusedState, COVARIANCE_STATES, STATUS_DIVERGED_RESET,
    STATUS_RESTARTED_AFTER_GAP,
};
pub use header::Header;
pub use health::{
    CorruptCounts, HealthEntry, HealthReport, HealthState, ReportTrigger, MAX_HEALTH_ENTRIES,
};
pub use log_line::{LogLevel, LogLine, LOG_FILE_BYTES, LOG_MESSAGE_BYTES};
pub use registry::{AnySample, SensorKind, SensorPayload, SensorSample};
// Every sensor payload, whichever are added.
pub use sensors::*;
pub use truth::TruthSample;

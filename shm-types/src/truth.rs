use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::Header;

/// The simulated body's true state at one instant: what a simulation's estimates are scored
/// against. Published by the simulated IMU at the instant of each of its samples (same
/// `sample_ns`), so every IMU sample has its truth. Fields as in [`crate::FusedState`].
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/TruthSample")]
pub struct TruthSample {
    pub header: Header,
    /// Attitude, body to navigation frame, unit quaternion (w, x, y, z).
    pub attitude_wxyz: [f64; 4],
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    /// Body angular rate, rad/s, body frame.
    pub angular_rate_rad_s: [f64; 3],
    /// Specific force (what an ideal accelerometer reads), m/s², body frame.
    pub specific_force_m_s2: [f64; 3],
    /// Acceleration, gravity removed, navigation frame, m/s².
    pub acceleration_m_s2: [f64; 3],
    /// Velocity, navigation frame, m/s.
    pub velocity_m_s: [f64; 3],
    /// Position from the start point, navigation frame, m.
    pub position_m: [f64; 3],
}

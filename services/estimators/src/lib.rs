//! Estimator math: pure, deterministic, no I/O and no IPC, so the fusion daemon and offline
//! replay run exactly the same code. Frames and angles are those of `shm-types` (body FLU,
//! navigation ENU, Z-Y-X Euler angles); each module says where in the dissertation it comes from.

pub mod attitude;
pub mod calibration;
pub mod complementary;
pub mod engine;
pub mod error_state;
pub mod gravity;
pub mod gravity_kf;
pub mod grouped_average;
pub mod kalman;
pub mod lns;
pub mod mekf;
pub mod plausibility;
pub mod prefilter;
pub mod range;
pub mod rejected;
pub mod speed_of_sound;

pub use rejected::Rejected;

/// Standard gravity, m/s². (The dissertation's calibration uses Kyiv's local 9.8106.)
pub const STANDARD_GRAVITY: f64 = 9.80665;

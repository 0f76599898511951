//! One adapter per estimation method: each turns the engine's samples into its filter's inputs
//! and its filter's state into an [`super::Estimate`].

pub mod complementary;
pub mod error_state;
pub mod gravity_kf;
mod imu_steps;
pub mod lns;
pub mod mekf;
mod newest;

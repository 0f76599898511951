//! The simulated robot: one deterministic motion and environment, and what each sensor reads.
//! Every driver of a pipeline gets the same motion epoch from `shmfusion up`, so the IMU and the
//! magnetometer describe the same body at the same instant.

pub mod environment;
pub mod motion;
pub mod sensors;

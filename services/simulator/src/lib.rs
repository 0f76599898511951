//! The shmfusion simulator: trajectories with ground truth and the dissertation's sensor error
//! models. Pure: no IPC, no clock, no files except the CSV module's reader and writer.
//!
//! * [`trajectory`] / [`scenario`]: closed-form motion with [`Truth`] (attitude, body rate,
//!   specific force, velocity, position), built-in scenarios and scripted segment lists;
//!   [`handheld`]: random handheld-style swings and acceleration bursts from a seed;
//! * [`noise`]: the per-axis random errors (turn-on bias, white noise, Markov bias instability,
//!   random walk, temperature coefficient), discretised exactly for any step;
//! * [`triaxial`]: the deterministic device errors through the §6.3 calibration model, with
//!   saturation and quantisation; [`imu`], [`magnetometer`], [`climate`], [`ranger`], [`gnss`],
//!   [`odometry`]: the sensors; [`presets`]: the named devices with the dissertation's figures;
//! * [`simulation`]: a rig sampled offline, merged in time; [`csv`]: its file format.
//!
//! Deterministic: every sensor draws from its own ChaCha20 stream derived from the seed and its
//! name ([`rng`]), so the same seed gives byte-identical output.

pub mod climate;
pub mod csv;
pub mod environment;
pub mod gnss;
pub mod handheld;
pub mod imu;
pub mod magnetometer;
pub mod noise;
pub mod odometry;
pub mod presets;
pub mod ranger;
pub mod rng;
pub mod scenario;
pub mod sensor;
pub mod simulation;
pub mod trajectory;
pub mod triaxial;
pub mod truth;

pub use presets::{Preset, SensorSettings};
pub use scenario::Scenario;
pub use sensor::SimSensor;
pub use shm_types::SensorSample;
pub use simulation::{RigSensor, SimRecord, Simulation};
pub use trajectory::{Segment, Trajectory, TrajectoryError, Vibration};
pub use truth::Truth;

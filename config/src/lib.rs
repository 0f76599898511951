//! Configuration of the shmfusion pipeline: which processes `shmfusion up` starts and with what
//! settings.
//!
//! The configuration is one TOML file; [`DEFAULT_TOML`] is the embedded default and the reference
//! for its schema. [`Config::load`] and [`Config::parse`] read and validate it completely, so that
//! a process never starts on a configuration another process would reject.
//!
//! Every problem is a [`ConfigError`] that displays as one line,
//! `origin:line: key = value: message`, for example
//! `config/bad.toml:12: process[2] (climate).rate_hz = 0: rate must be a positive number of hertz`.
//! Process indices in key paths count `[[process]]` tables from 0, in file order.
//!
//! This crate does no I/O beyond reading the file it is given.

mod decode;
mod error;
pub mod limits;
mod load;
mod model;
mod validate;
mod write;

pub use decode::bridge;
pub use decode::device_source;
pub use model::channels;

pub use bridge::{BridgeSettings, ImportedChannel, WireEncoding, ZenohMode};
pub use channels::publishes_truth;
pub use decode::calibration::{CalibrationSettings, LinearCalibration, SensorCalibration};
pub use decode::prefilter::{ChannelFilter, Extrapolation, PrefilterConfig, PREFILTER_CHANNELS};
pub use decode::script::{load_script, parse_script};
pub use decode::site::Site;
pub use device_source::{
    DeviceSource, I2cDevice, I2cSettings, ReplayFormat, ReplaySettings, ReplayTiming, SerialFormat,
    SerialSettings,
};
pub use error::{ConfigError, MISSING};
pub use model::sensor_channel;
pub use model::{
    ComplementarySettings, Compression, Config, ControllerSettings, ErrorStateSettings,
    EstimatorMethod, EstimatorSettings, FoxgloveSettings, FusionSettings, HealthSettings, LnsModel,
    LnsSettings, LoggerSettings, NoiseSettings, Polled, PollingSettings, Process, Role, SensorKind,
    SensorSettings, SimScenario, SimSettings, Source, Trigger, DEFAULT_CHUNK_SIZE_BYTES,
    DEFAULT_FOXGLOVE_ADDRESS, DEFAULT_SIM_SCENARIO, DEFAULT_SIM_SEED, DEFAULT_STALE_AFTER_PERIODS,
    DEFAULT_TAU_S, MIN_CHUNK_SIZE_BYTES,
};

/// The embedded default configuration: every sensor simulated, so it runs on any machine.
pub const DEFAULT_TOML: &str = include_str!("../default.toml");

/// The [`Config::origin`] of the embedded default, as shown in its errors.
pub const EMBEDDED_ORIGIN: &str = "<embedded default>";

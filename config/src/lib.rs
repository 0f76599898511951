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
//!
//! Inside, the modules form layers that import only downwards:
//!
//! | layer | modules | imports |
//! |---|---|---|
//! | loading | `load` | everything below |
//! | cross-field checks | `validate` | `decode`'s located processes, `model`, `rules` |
//! | TOML decoders | `decode` | `model`, `rules`, `limits` |
//! | single-value rules | `rules`, [`limits`] | `model` (a constant) |
//! | configuration types | `model` | nothing of this crate |
//!
//! `write` turns a `model` back into TOML and imports only `model`; `error` is used by all.

mod decode;
mod error;
pub mod limits;
mod load;
mod model;
mod rules;
mod validate;
mod write;

pub mod bridge {
    //! A bridge process (`kind = "bridge"`, table `[process.bridge]`): which channels it exports
    //! over Zenoh, which of another pipeline's it imports, and how it reaches its peers.
    //!
    //! ```toml
    //! [[process]]
    //! name = "bridge"
    //! kind = "bridge"
    //! [process.bridge]
    //! mode = "peer"                              # or "client" (through a Zenoh router)
    //! listen = ["tcp/127.0.0.1:7447"]            # the default when neither listen nor connect is given
    //! connect = []                               # e.g. ["tcp/robot.local:7447"]
    //! export = ["fused/**", "health/*"]          # {channel}/{owner} of this pipeline
    //! import = ["robot/fused/**"]                # {remote prefix}/{channel}/{owner}
    //! remote_config = "robot.toml"               # the remote pipeline's configuration (default: the embedded one)
    //! encoding = "bincode"                       # or "json" (the MCAP log's JSON), for foreign clients
    //! zenoh_config = "zenoh.json5"               # a Zenoh configuration file: TLS, access control
    //! queue_samples = 1024                       # bounded queue each way; a full one drops (counted)
    //! ```
    //!
    //! The imported channels are resolved here, against the remote pipeline's configuration: the
    //! importing side's logger and health monitor then know every one of them, with its nominal
    //! rate, as if its own processes published it ([`crate::channels::published_channels`]).

    pub use crate::model::bridge::{
        pattern_matches, BridgeSettings, ImportedChannel, WireEncoding, ZenohMode, DEFAULT_LISTEN,
        DEFAULT_QUEUE_SAMPLES,
    };
    pub use crate::rules::{check_endpoint, ENDPOINT_PROTOCOLS};
}
pub use model::channels;
pub use model::device_source;

pub use bridge::{BridgeSettings, ImportedChannel, WireEncoding, ZenohMode};
pub use channels::publishes_truth;
pub use decode::script::{load_script, parse_script};
pub use device_source::{
    DeviceSource, I2cDevice, I2cSettings, ReplayFormat, ReplaySettings, ReplayTiming, SerialFormat,
    SerialSettings,
};
pub use error::{ConfigError, MISSING};
pub use model::sensor_channel;
pub use model::Site;
pub use model::{CalibrationSettings, LinearCalibration, SensorCalibration};
pub use model::{ChannelFilter, Extrapolation, PrefilterConfig, PREFILTER_CHANNELS};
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

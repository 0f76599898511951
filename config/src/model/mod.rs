//! The validated configuration, as the rest of the pipeline sees it.
//!
//! These types hold only values that passed validation when they come from [`Config::parse`]:
//! rates are positive and finite, names are unique, references resolve. They carry no line
//! numbers; those matter only while the file is being read.

//!
//! This is the bottom layer of the crate: types and their plain methods only, one file per
//! concept. Nothing here reads TOML or checks a value; the decoders (`decode`) build these
//! types and the cross-field rules (`validate`) check them, both importing this module and
//! never the other way round.

pub mod bridge;
mod calibration;
pub mod channels;
mod config;
mod controller;
pub mod device_source;
mod estimator;
mod foxglove;
mod fusion;
mod health;
mod kind;
mod logger;
mod polling;
mod prefilter;
mod role;
mod sensor;
mod sim;
mod site;

pub use bridge::{BridgeSettings, ImportedChannel, WireEncoding, ZenohMode};
pub use calibration::{CalibrationSettings, LinearCalibration, SensorCalibration};
pub use config::{Config, Process};
pub use controller::{ControllerSettings, Trigger};
pub use estimator::{
    ComplementarySettings, ErrorStateSettings, EstimatorMethod, EstimatorSettings, LnsModel,
    LnsSettings, NoiseSettings, DEFAULT_TAU_S,
};
pub use foxglove::{FoxgloveSettings, DEFAULT_FOXGLOVE_ADDRESS};
pub use fusion::FusionSettings;
pub use health::{HealthSettings, DEFAULT_STALE_AFTER_PERIODS};
pub use kind::{sensor_channel, SensorKind};
pub use logger::{Compression, LoggerSettings, DEFAULT_CHUNK_SIZE_BYTES, MIN_CHUNK_SIZE_BYTES};
pub use polling::{Polled, PollingSettings};
pub use prefilter::{ChannelFilter, Extrapolation, PrefilterConfig, PREFILTER_CHANNELS};
pub use role::Role;
pub use sensor::{SensorSettings, Source};
pub use sim::{SimScenario, SimSettings, DEFAULT_SIM_SCENARIO, DEFAULT_SIM_SEED};
pub use site::Site;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for kind in SensorKind::ALL {
            assert_eq!(SensorKind::from_name(kind.name()), Some(kind));
        }
        for compression in Compression::all() {
            assert_eq!(
                Compression::from_name(compression.name()),
                Some(compression)
            );
        }
        for source in Source::all() {
            assert_eq!(Source::from_name(source.name()), Some(source));
        }
        assert_eq!(SensorKind::from_name("fusion"), None);
    }
}

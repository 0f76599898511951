//! The TOML decoders: from the file's tables to the configuration's types.

pub mod bridge;
pub(crate) mod calibration;
pub mod device_source;
pub(crate) mod document;
pub(crate) mod estimator;
pub(crate) mod fields;
pub(crate) mod polling;
pub(crate) mod prefilter;
pub(crate) mod process;
pub(crate) mod script;
pub(crate) mod sim_source;
pub(crate) mod site;

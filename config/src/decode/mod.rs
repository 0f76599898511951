//! The TOML decoders: from the file's tables to the configuration's types ([`crate::model`]).
//!
//! Each decoder reads one table and checks each value as it reads it (with the single-value
//! rules of [`crate::rules`] and [`crate::limits`]), so that an error points at the key. They
//! import the model, the field helpers (`document`, `fields`) and those rules, never the
//! cross-field checks (`validate`) or loading, which call them.

pub(crate) mod bridge;
pub(crate) mod calibration;
pub(crate) mod device_source;
pub(crate) mod document;
pub(crate) mod estimator;
pub(crate) mod fields;
pub(crate) mod polling;
pub(crate) mod prefilter;
pub(crate) mod process;
pub(crate) mod root;
pub(crate) mod script;
pub(crate) mod sim_source;
pub(crate) mod site;

//! The one code path from sensor samples to estimates, shared by the fusion daemon and offline
//! replay.
//!
//! ```text
//! Sample ─▶ checks (finite, in range) ─▶ calibration (§6.3) ─▶ pre-filters (§5.2) ─▶ every estimator
//!                                                                      each at its own rate ─▶ Output
//! ```
//!
//! [`Engine`] owns the estimators and runs them side by side in sample time; [`Estimator`] is
//! what a method offers it; [`Estimate`] and [`Status`] are what comes out. Nothing here does
//! I/O or reads a clock.

pub mod adapters;
pub mod checks;
pub mod conditioning;
#[allow(clippy::module_inception)]
mod engine;
pub mod estimate;
pub mod estimator;
pub mod prefilter;
pub mod sample;
pub mod status;

pub use checks::InputLimits;
pub use conditioning::Calibration;
pub use engine::{Engine, EngineError, EngineSettings, EstimatorCounts, Output};
pub use estimate::{Estimate, COVARIANCE_STATES, NOT_ESTIMATED};
pub use estimator::{ComplementaryConfig, Estimator, EstimatorSpec, Handled, Method};
pub use prefilter::PrefilterSettings;
pub use sample::{
    ClimateSample, GnssSample, ImuSample, MagSample, OdometrySample, RangeSample, Sample, Sensor,
};
pub use status::{stale_after_s, SampleCounts, SensorFlags, Status};

#[cfg(test)]
mod tests;

//! The fusion daemon's settings.

use super::calibration::CalibrationSettings;
use super::estimator::EstimatorSettings;
use super::prefilter::PrefilterConfig;

/// Settings of the fusion daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionSettings {
    /// Rate of the daemon's loop of absolute deadlines, hertz: no estimator runs faster.
    pub rate_hz: f64,
    /// Corrections applied to the inputs of every estimator; empty for data that is already
    /// calibrated.
    pub calibration: CalibrationSettings,
    /// The pre-filters in front of every estimator's inputs; empty passes values through.
    pub prefilter: PrefilterConfig,
    /// The estimators it runs side by side, in file order; at least one.
    pub estimators: Vec<EstimatorSettings>,
}

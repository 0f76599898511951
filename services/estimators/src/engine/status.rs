//! Per-sensor bookkeeping in sample time: when each sensor last sent something, whether its
//! newest sample was rejected, and the counts of what happened to its samples.

use super::sample::Sensor;

/// Flags of one sensor in one output.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SensorFlags {
    /// A sample of it went into this estimator since its previous output.
    pub used: bool,
    /// Nothing arrived from it within its staleness limit (or never anything).
    pub stale: bool,
    /// A sample of it failed the checks or a pre-filter since this estimator's previous
    /// output, or its newest sample did.
    pub rejected: bool,
}

/// Flags of one output: one [`SensorFlags`] per [`Sensor`], and divergence.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Status {
    pub sensors: [SensorFlags; Sensor::COUNT],
    /// The estimator diverged (non-finite or implausible state) and was reset.
    pub diverged_reset: bool,
    /// The IMU fell silent for longer than the estimator can integrate across (the sensor or
    /// this process was held up), so it was started afresh from the samples after the gap.
    pub restarted: bool,
}

impl Status {
    pub fn sensor(&self, sensor: Sensor) -> SensorFlags {
        self.sensors[sensor.index()]
    }
}

/// What happened to one sensor's samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SampleCounts {
    /// Passed every check and went to the estimators.
    pub accepted: u64,
    /// Non-finite or out of range.
    pub rejected: u64,
    /// Replaced (then used) or refused by a pre-filter.
    pub filtered: u64,
    /// Older than samples already processed, dropped.
    pub late: u64,
}

/// The staleness limit of a sensor publishing at `rate_hz`, s: the one rule of every process
/// ([`shm_types::rules::stale_after_s`]).
pub use shm_types::rules::stale_after_s;

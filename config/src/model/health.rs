//! The health monitor's settings.

/// How many nominal periods a publisher may stay silent before the health monitor calls it stale
/// (the one staleness rule of every process).
pub const DEFAULT_STALE_AFTER_PERIODS: f64 = shm_types::rules::STALE_AFTER_PERIODS;

/// Settings of the health monitor.
#[derive(Debug, Clone, PartialEq)]
pub struct HealthSettings {
    /// Report and table print rate, hertz.
    pub rate_hz: f64,
    /// A publisher silent for this many of its nominal periods is reported stale.
    pub stale_after_periods: f64,
}

//! The health report's record: one entry per watched publisher, states by name.

use schemars::JsonSchema;
use serde::Serialize;
use shm_types::{CorruptCounts, HealthEntry, HealthReport, HealthState, ReportTrigger};

use crate::header::{HeaderRecord, UnixClock};
use crate::number::Reading;

/// A publisher's state, by name.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum StateName {
    /// Nothing seen yet, and its process is not known to be dead.
    Waiting,
    /// Publishing at about its nominal rate.
    Ok,
    /// Its process is alive (or unknown) but nothing arrived in time.
    Stale,
    /// Its process is dead or gone.
    Dead,
    /// Publishing at more than twice its nominal rate.
    Flood,
    /// A number that is no state (a corrupt report).
    Unknown,
}

impl StateName {
    pub fn of(code: u32) -> Self {
        match HealthState::from_code(code) {
            Some(HealthState::Waiting) => StateName::Waiting,
            Some(HealthState::Ok) => StateName::Ok,
            Some(HealthState::Stale) => StateName::Stale,
            Some(HealthState::Dead) => StateName::Dead,
            Some(HealthState::Flood) => StateName::Flood,
            None => StateName::Unknown,
        }
    }
}

/// Why the report was published.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TriggerName {
    /// The regular report at the monitor's rate.
    Periodic,
    /// Some publisher changed state; published at once.
    Transition,
    /// A number that is no trigger (a corrupt report).
    Unknown,
}

/// Samples of one publisher that failed the checks every reader applies, by kind.
#[derive(Debug, Serialize, JsonSchema)]
pub struct CorruptRecord {
    /// A NaN or infinite number in the sample.
    pub non_finite: u64,
    /// A finite value outside what the sensor can measure (or a sample time in the future).
    pub out_of_range: u64,
    /// A sample time older than the publisher's previous sample.
    pub time_backwards: u64,
    /// The same sample number twice in a row.
    pub duplicate_seq: u64,
}

impl From<&CorruptCounts> for CorruptRecord {
    fn from(c: &CorruptCounts) -> Self {
        Self {
            non_finite: c.non_finite,
            out_of_range: c.out_of_range,
            time_backwards: c.time_backwards,
            duplicate_seq: c.duplicate_seq,
        }
    }
}

/// One publisher's health.
#[derive(Debug, Serialize, JsonSchema)]
pub struct EntryRecord {
    /// The publisher's topic, `/{channel}/{name}`.
    pub publisher: String,
    /// Its state now.
    pub state: StateName,
    /// Its state before the last change.
    pub previous_state: StateName,
    /// When the monitor saw the last change, monotonic clock ns; null: never changed.
    pub changed_ns: Option<u64>,
    /// Whether the shared-memory layer lists the publisher's process as alive.
    pub node_alive: bool,
    /// The rate it should publish at, Hz.
    pub nominal_rate_hz: Reading,
    /// The rate it published at over the last second, Hz.
    pub rate_hz: Reading,
    /// Time since its newest sample was published, ms; null: nothing seen yet.
    pub last_seen_age_ms: Option<Reading>,
    /// Samples received since the monitor started.
    pub received: u64,
    /// Samples missing from its sample numbers since the monitor started.
    pub sequence_gaps: u64,
    /// Corrupt samples received since the monitor started, by kind.
    pub corrupt: CorruptRecord,
}

impl EntryRecord {
    pub fn new(e: &HealthEntry) -> Self {
        Self {
            publisher: e.name.as_str().to_string(),
            state: StateName::of(e.state),
            previous_state: StateName::of(e.previous_state),
            changed_ns: (e.changed_ns != 0).then_some(e.changed_ns),
            node_alive: e.node_alive,
            nominal_rate_hz: Reading(e.nominal_rate_hz),
            rate_hz: Reading(e.rate_hz),
            last_seen_age_ms: (e.last_seen_age_ns != u64::MAX)
                .then_some(Reading(e.last_seen_age_ns as f64 * 1e-6)),
            received: e.received,
            sequence_gaps: e.sequence_gaps,
            corrupt: CorruptRecord::from(&e.corrupt),
        }
    }
}

/// The health of every publisher of the pipeline, as the health monitor judges it.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.HealthReport")]
pub struct HealthRecord {
    pub header: HeaderRecord,
    /// Why this report was published.
    pub trigger: TriggerName,
    /// One entry per watched publisher.
    pub entries: Vec<EntryRecord>,
}

impl HealthRecord {
    pub fn new(r: &HealthReport, clock: &UnixClock) -> Self {
        let count = (r.count as usize).min(r.entries.len());
        Self {
            header: HeaderRecord::new(&r.header, clock),
            trigger: match ReportTrigger::from_code(r.trigger) {
                Some(ReportTrigger::Periodic) => TriggerName::Periodic,
                Some(ReportTrigger::Transition) => TriggerName::Transition,
                None => TriggerName::Unknown,
            },
            entries: r.entries[..count].iter().map(EntryRecord::new).collect(),
        }
    }
}

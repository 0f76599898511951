use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{FixedName, Header};

/// How many publishers one health report can describe.
pub const MAX_HEALTH_ENTRIES: usize = 16;

/// The health monitor's verdict on one publisher.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HealthState {
    /// Nothing seen yet, and its node is not known to be dead.
    Waiting = 0,
    /// Publishing at about its nominal rate.
    Ok = 1,
    /// Its node is alive (or unknown) but nothing arrived within the stale deadline.
    Stale = 2,
    /// iceoryx2 reports its node dead, or its node is gone.
    Dead = 3,
    /// Publishing at more than twice its nominal rate.
    Flood = 4,
}

impl HealthState {
    pub const ALL: [HealthState; 5] = [
        HealthState::Waiting,
        HealthState::Ok,
        HealthState::Stale,
        HealthState::Dead,
        HealthState::Flood,
    ];

    /// The state of a number, `None` for one that is no state.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u32 == code)
    }

    /// Its name in tables, logs and the log file: `WAITING`, `OK`, `STALE`, `DEAD`, `FLOOD`.
    pub const fn name(self) -> &'static str {
        match self {
            HealthState::Waiting => "WAITING",
            HealthState::Ok => "OK",
            HealthState::Stale => "STALE",
            HealthState::Dead => "DEAD",
            HealthState::Flood => "FLOOD",
        }
    }
}

impl core::fmt::Display for HealthState {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Samples of one publisher that failed the screening every reader applies (see the runtime's
/// `screen` module): counted by the health monitor, refused by the fusion daemon.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/CorruptCounts")]
pub struct CorruptCounts {
    /// A NaN or infinite number in the payload.
    pub non_finite: u64,
    /// A finite value outside what the sensor can measure (or a sample time from the future).
    pub out_of_range: u64,
    /// A sample time older than the previous sample of the same publisher.
    pub time_backwards: u64,
    /// The same sequence number twice in a row from the same publisher.
    pub duplicate_seq: u64,
}

impl CorruptCounts {
    pub fn total(&self) -> u64 {
        self.non_finite + self.out_of_range + self.time_backwards + self.duplicate_seq
    }
}

/// Why a [`HealthReport`] was published.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportTrigger {
    /// The regular report at the configured rate.
    Periodic = 0,
    /// At least one publisher changed state; published at once, so every transition is on the
    /// bus (and in the log) within one detection period of the monitor noticing it.
    Transition = 1,
}

impl ReportTrigger {
    /// The trigger of a number, `None` for one that is no trigger.
    pub fn from_code(code: u32) -> Option<Self> {
        [ReportTrigger::Periodic, ReportTrigger::Transition]
            .into_iter()
            .find(|t| *t as u32 == code)
    }

    /// Its name in the log file: `periodic` or `transition`.
    pub const fn name(self) -> &'static str {
        match self {
            ReportTrigger::Periodic => "periodic",
            ReportTrigger::Transition => "transition",
        }
    }
}

/// One publisher in a [`HealthReport`].
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/HealthEntry")]
pub struct HealthEntry {
    /// The publishing process's configured name.
    pub name: FixedName,
    /// A [`HealthState`] as its number.
    pub state: u32,
    /// Whether iceoryx2 lists the publisher's node as alive.
    pub node_alive: bool,
    pub reserved: [u8; 3],
    pub nominal_rate_hz: f64,
    /// Rate measured over the last report period, Hz.
    pub rate_hz: f64,
    /// Time since the newest sample was published, ns (`u64::MAX` if none yet).
    pub last_seen_age_ns: u64,
    pub received: u64,
    /// Samples missing from the sequence numbers since the monitor started.
    pub sequence_gaps: u64,
    /// The state before the last change (a [`HealthState`] as its number).
    pub previous_state: u32,
    pub reserved2: u32,
    /// `CLOCK_MONOTONIC` ns at which the monitor saw the last change of state (0: never changed).
    pub changed_ns: u64,
    /// Corrupt samples received since the monitor started.
    pub corrupt: CorruptCounts,
}

/// The health of every publisher of the pipeline.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/HealthReport")]
pub struct HealthReport {
    pub header: Header,
    /// How many of `entries` are filled.
    pub count: u32,
    /// A [`ReportTrigger`] as its number.
    pub trigger: u32,
    pub entries: [HealthEntry; MAX_HEALTH_ENTRIES],
}

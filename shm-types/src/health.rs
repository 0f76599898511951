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

/// One publisher in a [`HealthReport`].
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v1/HealthEntry")]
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
}

/// The health of every publisher of the pipeline.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v1/HealthReport")]
pub struct HealthReport {
    pub header: Header,
    /// How many of `entries` are filled.
    pub count: u32,
    pub reserved: u32,
    pub entries: [HealthEntry; MAX_HEALTH_ENTRIES],
}

//! The header every record starts with, and the clock that turns its times into Unix time.

use schemars::JsonSchema;
use serde::Serialize;
use shm_types::Header;

/// The offset from `CLOCK_MONOTONIC` to Unix time, read once: every header time of a run is
/// monotonic, and this turns it into the wall-clock time a viewer's timeline shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnixClock {
    /// Unix time minus `CLOCK_MONOTONIC`, ns.
    pub unix_minus_monotonic_ns: i128,
}

impl UnixClock {
    /// Reads both clocks now.
    pub fn now() -> Self {
        let unix_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i128);
        let monotonic = shmfusion_runtime::clock::monotonic_ns() as i128;
        Self {
            unix_minus_monotonic_ns: unix_ns - monotonic,
        }
    }

    /// The Unix time (ns) of a `CLOCK_MONOTONIC` time; 0 before 1970 (a corrupt time).
    pub fn unix_ns(&self, monotonic_ns: u64) -> u64 {
        let t = monotonic_ns as i128 + self.unix_minus_monotonic_ns;
        t.clamp(0, u64::MAX as i128) as u64
    }
}

/// The record of a sample's header.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct HeaderRecord {
    /// The publisher's sample number: 0 for its first sample, then one more for each sample it
    /// sends. A jump means samples were missed.
    pub seq: u64,
    /// When the measurement was taken (for a fused state: the instant the estimate refers to),
    /// in nanoseconds of the machine's monotonic clock (CLOCK_MONOTONIC, counted from boot).
    pub sample_ns: u64,
    /// When the sample was handed to shared memory, monotonic clock nanoseconds.
    pub publish_ns: u64,
    /// `sample_ns` as Unix time (nanoseconds since 1970-01-01 UTC); the message's log time.
    pub sample_unix_ns: u64,
    /// `publish_ns` as Unix time, nanoseconds; the message's publish time.
    pub publish_unix_ns: u64,
    /// A hash of the publishing process's name, which tells two publishers of one channel
    /// apart (a restarted driver, a fault injector).
    pub source_id: u32,
}

impl HeaderRecord {
    pub fn new(header: &Header, clock: &UnixClock) -> Self {
        Self {
            seq: header.seq,
            sample_ns: header.sample_ns,
            publish_ns: header.publish_ns,
            sample_unix_ns: clock.unix_ns(header.sample_ns),
            publish_unix_ns: clock.unix_ns(header.publish_ns),
            source_id: header.source_id,
        }
    }
}

use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The common header at the start of every payload.
#[repr(C)]
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[type_name("shmfusion/v3/Header")]
pub struct Header {
    /// Per-publisher sequence number: 0 for the first sample, then +1 for every sample sent.
    /// A subscriber that sees a jump has missed samples.
    pub seq: u64,
    /// `CLOCK_MONOTONIC` nanoseconds at which the measurement was taken (for a fused state, the
    /// time the estimate refers to).
    pub sample_ns: u64,
    /// `CLOCK_MONOTONIC` nanoseconds at which the sample was handed to iceoryx2.
    pub publish_ns: u64,
    /// Identifies the publishing process (a hash of its configured name, see the runtime).
    pub source_id: u32,
    /// Explicit padding so the layout has no hidden bytes.
    pub reserved: u32,
}

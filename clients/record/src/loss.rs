//! The logger's account of what it could not keep.

use schemars::JsonSchema;
use serde::Serialize;

use crate::header::UnixClock;

/// What the logger lost of one topic since it started.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, JsonSchema)]
pub struct TopicLoss {
    /// The topic, `/{channel}/{name}`.
    pub topic: String,
    /// Samples that were published but never reached the logger: its shared-memory queue
    /// overflowed before it was drained (counted from gaps in the sample numbers).
    pub missed_in_queue: u64,
    /// Samples the logger read but had to drop because the file writer was too far behind.
    pub dropped_by_writer: u64,
}

/// The logger's losses so far, written whenever they grow (at most once a second) and when it
/// stops: a log without one of these lost nothing.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(rename = "shmfusion.LoggerLoss")]
pub struct LossRecord {
    /// When this account was written, monotonic clock ns.
    pub time_ns: u64,
    /// The same as Unix time, ns (the message's log time).
    pub time_unix_ns: u64,
    /// Samples lost over all topics.
    pub total: u64,
    /// Topics that lost samples, with their counts since the logger started.
    pub topics: Vec<TopicLoss>,
}

impl LossRecord {
    pub fn new(time_ns: u64, clock: &UnixClock, topics: Vec<TopicLoss>) -> Self {
        Self {
            time_ns,
            time_unix_ns: clock.unix_ns(time_ns),
            total: topics
                .iter()
                .map(|t| t.missed_in_queue + t.dropped_by_writer)
                .sum(),
            topics,
        }
    }
}

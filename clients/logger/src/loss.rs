//! What the logger could not keep, per topic: counted, logged and written into the log itself.

use shmfusion_record::loss::TopicLoss;

use crate::writer::Batch;

/// The logger's losses so far.
pub struct Losses {
    topics: Vec<String>,
    /// Per subscriber: samples its shared-memory queue overflowed with (sequence gaps).
    missed: Vec<u64>,
    /// Per subscriber: drained samples the writer's queue had no room for.
    dropped: Vec<u64>,
    /// When a drop was last logged, monotonic ns (at most one warning a second).
    warned_ns: Option<u64>,
}

impl Losses {
    pub fn new(topics: Vec<String>) -> Self {
        let n = topics.len();
        Self {
            topics,
            missed: vec![0; n],
            dropped: vec![0; n],
            warned_ns: None,
        }
    }

    pub fn set_missed(&mut self, index: usize, gaps: u64) {
        if gaps > self.missed[index] {
            tracing::warn!(
                topic = %self.topics[index],
                missed = gaps - self.missed[index],
                "samples overflowed the logger's queue before it drained them"
            );
        }
        self.missed[index] = gaps;
    }

    /// Counts the samples of a batch the writer could not take.
    pub fn dropped(&mut self, batch: &Batch) {
        for (index, _) in &batch.samples {
            self.dropped[*index] += 1;
        }
        let now = shmfusion_runtime::clock::monotonic_ns();
        if self
            .warned_ns
            .is_none_or(|at| now.saturating_sub(at) >= 1_000_000_000)
        {
            self.warned_ns = Some(now);
            tracing::warn!(
                samples = batch.samples.len(),
                dropped_so_far = self.dropped.iter().sum::<u64>(),
                "the file writer is behind; dropping drained samples (counted in /logger/loss)"
            );
        }
    }

    /// The topics that lost anything, with their counts.
    pub fn snapshot(&self) -> Vec<TopicLoss> {
        (0..self.topics.len())
            .filter(|&i| self.missed[i] + self.dropped[i] > 0)
            .map(|i| TopicLoss {
                topic: self.topics[i].clone(),
                missed_in_queue: self.missed[i],
                dropped_by_writer: self.dropped[i],
            })
            .collect()
    }

    /// The snapshot as `{topic: {missed_in_queue, dropped_by_writer}}`, for the final report.
    pub fn snapshot_json(&self) -> serde_json::Value {
        self.snapshot()
            .into_iter()
            .map(|t| {
                (
                    t.topic,
                    serde_json::json!({
                        "missed_in_queue": t.missed_in_queue,
                        "dropped_by_writer": t.dropped_by_writer,
                    }),
                )
            })
            .collect::<serde_json::Map<_, _>>()
            .into()
    }
}

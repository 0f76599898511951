//! The writer thread: encodes the drained samples, writes them into the MCAP file, closes a
//! chunk every flush period, and writes the loss account whenever it grew.

use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError};
use shm_types::AnySample;
use shmfusion_record::loss::{LossRecord, TopicLoss};
use shmfusion_runtime::clock::monotonic_ns;

use crate::recorder::Recorder;

/// One drain of every queue, with the losses counted up to it.
pub struct Batch {
    /// Samples with the index of their published channel.
    pub samples: Vec<(usize, AnySample)>,
    /// When they were drained (`CLOCK_MONOTONIC`, ns).
    pub drained_ns: u64,
    pub losses: Vec<TopicLoss>,
}

fn total(losses: &[TopicLoss]) -> u64 {
    losses
        .iter()
        .map(|t| t.missed_in_queue + t.dropped_by_writer)
        .sum()
}

/// Writes batches until the drain side hangs up, then the final loss account; returns the
/// recorder to be finished. A write error ends the thread (and with it the drain side's
/// sends), so it is reported once.
pub fn run(
    mut recorder: Recorder,
    batches: Receiver<Batch>,
    flush_period_ns: u64,
) -> anyhow::Result<Recorder> {
    let mut next_flush = monotonic_ns() + flush_period_ns;
    let mut losses = Vec::new();
    let mut losses_written = 0;
    loop {
        let wait = next_flush.saturating_sub(monotonic_ns());
        match batches.recv_timeout(Duration::from_nanos(wait)) {
            Ok(batch) => {
                for (index, sample) in &batch.samples {
                    recorder.write(*index, sample, batch.drained_ns)?;
                }
                losses = batch.losses;
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        let now = monotonic_ns();
        if now >= next_flush {
            if total(&losses) != losses_written {
                losses_written = total(&losses);
                recorder.write_loss(&LossRecord::new(now, recorder.clock(), losses.clone()))?;
            }
            recorder.flush()?;
            while next_flush <= now {
                next_flush += flush_period_ns;
            }
        }
    }
    // Always at the end, so that a complete log says what it lost, if only nothing.
    let now = monotonic_ns();
    recorder.write_loss(&LossRecord::new(now, recorder.clock(), losses))?;
    Ok(recorder)
}

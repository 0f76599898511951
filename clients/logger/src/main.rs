//! The logger: records every channel of the pipeline into one MCAP file.
//!
//! Messages are JSON with a JSON Schema per channel, so Foxglove and the `mcap` Python package
//! read them without shmfusion's types. Each message's MCAP log time is its header's
//! `sample_ns` (when the measurement was taken) and its publish time the header's
//! `publish_ns`; both are `CLOCK_MONOTONIC`, and the file's `shmfusion` metadata record holds
//! the offset to wall-clock time. A channel a bridge imports from another host carries that
//! host's clock in its header, so its log time is the time the logger received it instead. Chunks are closed at least once a second, so a crash loses at
//! most the last second.

mod recorder;

use std::process::ExitCode;

use shmfusion_config::Role;
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::clock::sleep_until_ns;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::topology::published_channels;
use shmfusion_runtime::{ProcessContext, Schedule};

use recorder::Recorder;

/// Longest time a message waits in an open chunk before the chunk is written out.
pub const FLUSH_PERIOD_NS: u64 = 1_000_000_000;
/// How often the queues are drained into the open chunk.
const DRAIN_PERIOD_NS: u64 = 20_000_000;

fn main() -> ExitCode {
    shmfusion_runtime::run("logger", run)
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Logger(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a logger", context.name());
    };
    let path = match &context.output {
        Some(path) => path.clone(),
        None => recorder::default_path(&context.log_dir, &context.prefix),
    };
    let channels = published_channels(&context.config);
    let subscribers = channels
        .iter()
        .map(|c| any_subscriber::subscribe(&context.bus, c))
        .collect::<Result<Vec<Box<dyn AnySubscriber>>, _>>()?;
    // Past a file size limit (RLIMIT_FSIZE) the kernel would kill the logger with SIGXFSZ;
    // ignored, the write fails with EFBIG instead and the logger says so, as for a full disk.
    // SAFETY: setting a signal to SIG_IGN has no handler to run.
    unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) };
    let mut recorder = Recorder::create(&path, settings, &context, &subscribers)?;
    let path = recorder.path().to_path_buf();
    tracing::info!(path = %path.display(), channels = subscribers.len(), "recording");

    // The logger drains in batches on its own schedule instead of being woken by every sample:
    // nothing waits for the file, and on a small machine each process a sample wakes delays the
    // others it wakes (the fusion daemon's hop latency, shmfusion bench). The queues hold
    // SUBSCRIBER_BUFFER samples, many batch periods even at 1 kHz.
    let mut schedule = Schedule::new(monotonic_ns(), 1e9 / DRAIN_PERIOD_NS as f64);
    let mut next_flush = monotonic_ns() + FLUSH_PERIOD_NS;
    context.ready();
    while !context.should_stop() {
        if let Due::Wait { deadline_ns } = schedule.due(monotonic_ns()) {
            // A signal cuts the sleep short; the loop condition then sees it.
            sleep_until_ns(context.bounded(deadline_ns));
            continue;
        }
        recorder.take(&subscribers)?;
        if monotonic_ns() >= next_flush {
            recorder.flush()?;
            next_flush += FLUSH_PERIOD_NS;
        }
    }
    // What was published before the stop and is still queued belongs in the file too.
    recorder.take(&subscribers)?;
    let counts = recorder.finish()?;
    println!(
        "{}",
        serde_json::json!({ "process": context.name(), "path": path, "messages": counts })
    );
    Ok(())
}

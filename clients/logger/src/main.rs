//! The logger: records every channel of the pipeline into one MCAP file.
//!
//! Each channel is written as its record (JSON with a JSON Schema, `shmfusion-record`) and the
//! Foxglove well-known messages made from it (transforms, poses, GNSS fixes, log lines). Each
//! message's MCAP log time is its header's `sample_ns` (when the measurement was taken) and its
//! publish time the header's `publish_ns`, both turned into Unix time so that a viewer's
//! timeline shows the day of the run; the headers inside the messages keep the monotonic times.
//! A channel a bridge imports from another host carries that host's clock in its header, so its
//! log time is the time the logger received it instead.
//! Chunks are closed at least once a second, so a crash loses at most the last second.
//!
//! Two threads: this one drains shared memory on a fixed schedule and only copies samples out;
//! the writer thread ([`writer`]) encodes, compresses and writes. A writer held up by the disk
//! or by compression does not hold up the draining (whose queues would overflow); if it falls
//! too far behind, the drained samples it cannot take are dropped and counted. Nothing is lost
//! silently: what overflowed the shared-memory queues (sequence gaps) and what the writer
//! dropped are written into the log itself, on `/logger/loss` ([`loss`]).

mod loss;
mod recorder;
mod writer;

use std::process::ExitCode;
use std::time::Duration;

use crossbeam_channel::TrySendError;
use shmfusion_config::channels::published_channels;
use shmfusion_config::Role;
use shmfusion_process::ProcessContext;
use shmfusion_record::UnixClock;
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::Schedule;

use loss::Losses;
use recorder::{Recorder, RunInfo};
use writer::Batch;

/// Longest time a message waits in an open chunk before the chunk is written out.
pub const FLUSH_PERIOD_NS: u64 = 1_000_000_000;
/// How often the queues are drained into the writer's queue.
const DRAIN_PERIOD_NS: u64 = 20_000_000;
/// Drained batches the writer may be behind before further ones are dropped (and counted):
/// 128 × 20 ms, 2.5 s of data.
const WRITER_QUEUE_BATCHES: usize = 128;

fn main() -> ExitCode {
    shmfusion_process::run("logger", run)
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Logger(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a logger", context.name());
    };
    let path = match &context.output {
        Some(path) => path.clone(),
        None => recorder::default_path(&context.log_dir, &context.prefix),
    };
    let mut channels = published_channels(&context.config);
    channels.push(shmfusion_record::log_channel());
    let subscribers = channels
        .iter()
        .map(|c| any_subscriber::subscribe(&context.bus, c))
        .collect::<Result<Vec<Box<dyn AnySubscriber>>, _>>()?;
    // Past a file size limit (RLIMIT_FSIZE) the kernel would kill the logger with SIGXFSZ;
    // ignored, the write fails with EFBIG instead and the logger says so, as for a full disk.
    // SAFETY: setting a signal to SIG_IGN has no handler to run.
    unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) };
    let recorder = Recorder::create(
        &path,
        settings,
        &RunInfo::of(&context),
        &channels,
        UnixClock::now(),
    )?;
    let path = recorder.path().to_path_buf();
    tracing::info!(path = %path.display(), channels = subscribers.len(), "recording");
    let topics: Vec<String> = channels.iter().map(|c| c.topic()).collect();
    let (to_writer, from_drain) = crossbeam_channel::bounded::<Batch>(WRITER_QUEUE_BATCHES);
    let writer = std::thread::Builder::new()
        .name("writer".to_string())
        .spawn(move || writer::run(recorder, from_drain, FLUSH_PERIOD_NS))
        .map_err(|e| anyhow::anyhow!("cannot start the writer thread: {e}"))?;

    // The logger drains in batches on its own schedule instead of being woken by every sample:
    // nothing waits for the file, and on a small machine each process a sample wakes delays the
    // others it wakes (the fusion daemon's hop latency, shmfusion bench). The queues hold
    // SUBSCRIBER_BUFFER samples, many batch periods even at 1 kHz.
    let mut schedule = Schedule::new(monotonic_ns(), 1e9 / DRAIN_PERIOD_NS as f64);
    let mut losses = Losses::new(topics);
    let mut writer_gone = false;
    context.ready();
    loop {
        let stopping = context.should_stop();
        if !stopping {
            if let Due::Wait { deadline_ns } = schedule.due(monotonic_ns()) {
                // A signal cuts the sleep short; the loop condition then sees it.
                context.sleep_until(deadline_ns);
                continue;
            }
        }
        // At the stop, what was published before it and is still queued belongs in the file too.
        let batch = drain(&subscribers, &mut losses)?;
        match to_writer.try_send(batch) {
            Ok(()) => {}
            Err(TrySendError::Full(batch)) => losses.dropped(&batch),
            Err(TrySendError::Disconnected(_)) => {
                writer_gone = true;
                break;
            }
        }
        if stopping {
            break;
        }
    }
    // Blocks until the writer has taken every batch; a writer that failed has dropped its end.
    if !writer_gone {
        let last = Batch {
            samples: Vec::new(),
            drained_ns: monotonic_ns(),
            losses: losses.snapshot(),
        };
        let _ = to_writer.send_timeout(last, Duration::from_secs(10));
    }
    drop(to_writer);
    let recorder = writer
        .join()
        .map_err(|_| anyhow::anyhow!("the writer thread panicked"))??;
    let counts = recorder.finish()?;
    println!(
        "{}",
        serde_json::json!({
            "process": context.name(),
            "path": path,
            "messages": counts,
            "lost": losses.snapshot_json(),
        })
    );
    Ok(())
}

/// Copies every queued sample of every subscriber into one batch for the writer.
fn drain(subscribers: &[Box<dyn AnySubscriber>], losses: &mut Losses) -> anyhow::Result<Batch> {
    let mut samples = Vec::new();
    let drained_ns = monotonic_ns();
    for (index, s) in subscribers.iter().enumerate() {
        s.drain_samples(&mut |sample| samples.push((index, sample)))?;
        losses.set_missed(index, s.gaps());
    }
    Ok(Batch {
        samples,
        drained_ns,
        losses: losses.snapshot(),
    })
}

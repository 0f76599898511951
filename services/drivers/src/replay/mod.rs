//! Replay: publishes a recording as if its sensor were attached now.
//!
//! Each driver process opens the file and publishes its own kind's samples, so one x-io
//! recording feeds an `imu` and a `magnetometer` process at once. Every sample keeps its
//! payload exactly; its header gets a new `sample_ns` = start + (recorded time − time of the
//! file's first record, of any kind), so the time differences are the recorded ones to the
//! nanosecond and two processes replaying the same file with the same start (the pipeline's
//! motion epoch) agree on every instant. The publisher numbers the samples afresh and stamps the
//! publish time, as for any sample.
//!
//! Timing:
//! * `original`: each sample is published at its new `sample_ns`.
//! * `fast`: one sample after the other, at most `fast_rate_hz`, with the same `sample_ns` as in
//!   `original`.
//!
//! No loss: the replay creates its service lossless (iceoryx2 without safe overflow) and
//! publishes with backpressure: when a subscriber's 512-sample queue is full, the next sample
//! waits for it instead of overwriting its oldest one. This needs the replay to create the
//! service, i.e. to start before its subscribers (`wait_for_subscribers` then holds the first
//! sample until they are there); if a subscriber created it first, the service overwrites and
//! the replay says so in a warning. A subscriber stuck for 5 s is given up on, per sample, with
//! a warning, so a dead one cannot hang the replay.
//!
//! With `wait_for_subscribers = N` the replay starts only when N subscribers are connected, so
//! that a test or an offline run records the whole file. When the file is done the process
//! stays up, silent, until it is stopped (the supervisor would restart a driver that exits).

use std::time::Duration;

use shmfusion_config::{ReplayFormat, ReplaySettings, ReplayTiming, SensorKind};
use shmfusion_formats::Format;
use shmfusion_process::ProcessContext;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::BusError;

use crate::bad_input::BadInput;
use crate::sensor_publisher::SensorPublisher;

/// A motion epoch older than this is not the start of this run (the driver was restarted):
/// the replay then starts now.
const STALE_EPOCH_NS: u64 = 5_000_000_000;

/// How often the subscriber count is checked while waiting for subscribers.
const SUBSCRIBER_POLL: Duration = Duration::from_millis(10);

/// The reader's format for a configured replay format.
fn format(format: &ReplayFormat) -> Format {
    match format {
        ReplayFormat::Xio => Format::Xio,
        ReplayFormat::Device(scale) => Format::Device(*scale),
        ReplayFormat::Mcap => Format::Mcap,
    }
}

pub fn run(
    context: ProcessContext,
    kind: SensorKind,
    settings: &ReplaySettings,
) -> anyhow::Result<()> {
    let mut publisher = lossless_publisher(&context, kind)?;
    let records = shmfusion_formats::open(&settings.path, &format(&settings.format))?;
    // An MCAP log may hold several publishers of this kind; `process` picks one by the source
    // id its samples carry.
    let source = settings
        .process
        .as_deref()
        .map(shmfusion_runtime::bus::source_id);
    tracing::info!(
        service = publisher.service(),
        path = %settings.path.display(),
        format = settings.format.name(),
        timing = ?settings.timing,
        "replaying"
    );
    // Ready before the readers start: they are started after this driver (its lossless
    // services must exist first), and it holds its first record until they subscribe.
    context.ready();
    wait_for_subscribers(&context, &publisher, settings.wait_for_subscribers);
    let now = monotonic_ns();
    let start_ns = if now.saturating_sub(context.epoch_ns) < STALE_EPOCH_NS {
        context.epoch_ns
    } else {
        now
    };
    let paced_start = monotonic_ns();
    let mut first_ns = None;
    let mut bad = BadInput::default();
    let mut sent: u64 = 0;
    for item in records {
        if context.should_stop() {
            break;
        }
        let mut record = match item {
            Ok(record) => record,
            Err(e) => {
                bad.report(shmfusion_formats::Problem::Format, &e);
                continue;
            }
        };
        let first = *first_ns.get_or_insert(record.sample_ns());
        if !publisher.accepts(&record) || source.is_some_and(|id| record.header().source_id != id) {
            continue;
        }
        // Saturating: the reader bounds each step, not the sum of a file's steps.
        let sample_ns = start_ns.saturating_add(record.sample_ns().saturating_sub(first));
        let due_ns = match settings.timing {
            ReplayTiming::Original => sample_ns,
            ReplayTiming::Fast { rate_hz } => {
                paced_start.saturating_add((sent as f64 * 1e9 / rate_hz) as u64)
            }
        };
        if !wait_until(&context, due_ns) {
            break;
        }
        record.header_mut().sample_ns = sample_ns;
        publisher.publish(record)?;
        sent += 1;
    }
    tracing::info!(
        published = publisher.published(),
        bad_records = bad.total(),
        "replay finished"
    );
    while !context.should_stop() {
        context.sleep_until(monotonic_ns() + 1_000_000_000);
    }
    Ok(())
}

/// A publisher on a lossless service; an overwriting one, with a warning, when a subscriber
/// created the service first.
fn lossless_publisher(
    context: &ProcessContext,
    kind: SensorKind,
) -> anyhow::Result<SensorPublisher> {
    match SensorPublisher::create(&context.bus, kind, Some(&context.shutdown)) {
        Err(BusError::Overwriting { service }) => {
            tracing::warn!(
                service,
                "a subscriber created the service before the replay: its queues overwrite, so a \
                 subscriber that falls {} samples behind loses samples",
                shmfusion_runtime::bus::SUBSCRIBER_BUFFER
            );
            Ok(SensorPublisher::create(&context.bus, kind, None)?)
        }
        other => Ok(other?),
    }
}

/// Sleeps until `deadline_ns`; false when the process is to stop first.
fn wait_until(context: &ProcessContext, deadline_ns: u64) -> bool {
    while monotonic_ns() < deadline_ns {
        if context.should_stop() {
            return false;
        }
        context.sleep_until(deadline_ns);
    }
    !context.should_stop()
}

fn wait_for_subscribers(context: &ProcessContext, publisher: &SensorPublisher, wanted: u32) {
    if wanted == 0 {
        return;
    }
    tracing::info!(wanted, "waiting for subscribers");
    while publisher.subscribers() < wanted as usize && !context.should_stop() {
        std::thread::sleep(SUBSCRIBER_POLL);
    }
}

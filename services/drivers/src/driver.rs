//! The loop every driver runs.

use shm_types::{Payload, TruthSample};
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{ProcessContext, Publisher, Schedule};

use crate::sim::{truth_sample, SimSource};

/// Publishes `acquire(t_ns)` at the process's configured rate until shutdown. `acquire` gets the
/// acquisition time (`CLOCK_MONOTONIC` ns), which becomes the sample's `header.sample_ns`; an
/// error from it ends the driver.
pub fn run<T: Payload>(
    context: ProcessContext,
    mut acquire: impl FnMut(u64) -> anyhow::Result<T>,
) -> anyhow::Result<()> {
    let rate_hz = context
        .process
        .role
        .rate_hz()
        .ok_or_else(|| anyhow::anyhow!("process `{}` has no rate", context.name()))?;
    let mut publisher = Publisher::<T>::create(&context.bus)?;
    tracing::info!(service = publisher.service(), rate_hz, "publishing");
    let mut schedule = Schedule::new(monotonic_ns(), rate_hz);
    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Tick { .. } => {
                let t_ns = monotonic_ns();
                let mut sample = acquire(t_ns)?;
                sample.header_mut().sample_ns = t_ns;
                publisher.publish(sample)?;
            }
            Due::Wait { deadline_ns } => {
                // A signal cuts the sleep short; the loop condition then sees it.
                sleep_until_ns(stop_bound(&context, deadline_ns));
            }
        }
    }
    if schedule.ticks_skipped() > 0 {
        tracing::warn!(
            skipped = schedule.ticks_skipped(),
            "samples skipped while stalled"
        );
    }
    tracing::info!(published = publisher.next_seq(), "done");
    Ok(())
}

/// Never sleeps past the end of `--duration`.
fn stop_bound(context: &ProcessContext, deadline_ns: u64) -> u64 {
    context
        .stop_at_ns
        .map_or(deadline_ns, |stop| deadline_ns.min(stop))
}

/// The `main` of the driver binary for `kind`: runs the configured source of that sensor.
pub fn main(kind: shmfusion_config::SensorKind) -> std::process::ExitCode {
    use shmfusion_config::{Role, Source};

    shmfusion_runtime::run(kind.name(), move |context| {
        let Role::Sensor(settings) = &context.process.role else {
            anyhow::bail!("process `{}` is not a sensor", context.name());
        };
        let settings = settings.clone();
        match settings.source {
            Source::Sim => run_sim(context, kind, settings),
        }
    })
}

/// A simulated sensor; a simulated IMU also publishes the truth at each of its samples.
fn run_sim(
    context: ProcessContext,
    kind: shmfusion_config::SensorKind,
    settings: shmfusion_config::SensorSettings,
) -> anyhow::Result<()> {
    use shmfusion_config::SensorKind;
    use shmfusion_sim::Measurement;

    let mut source = SimSource::new(
        context.name(),
        &settings.sim,
        settings.rate_hz,
        context.epoch_ns,
    );
    // The configuration pairs presets with their kinds; this guards hand-built settings.
    let preset = settings.sim.preset.name();
    let wrong = move |m: Measurement| {
        anyhow::anyhow!(
            "preset `{preset}` simulates {}, not {}",
            m.channel().name(),
            kind.name()
        )
    };
    match kind {
        SensorKind::Imu => {
            let mut truth = Publisher::<TruthSample>::create(&context.bus)?;
            tracing::info!(service = truth.service(), "publishing the simulated truth");
            run(context, move |t| match source.acquire(t) {
                (Measurement::Imu(sample), at) => {
                    truth.publish(truth_sample(&at, t))?;
                    Ok(sample)
                }
                (other, _) => Err(wrong(other)),
            })
        }
        SensorKind::Magnetometer => run(context, move |t| match source.acquire(t).0 {
            Measurement::Magnetometer(sample) => Ok(sample),
            other => Err(wrong(other)),
        }),
        SensorKind::Climate => run(context, move |t| match source.acquire(t).0 {
            Measurement::Climate(sample) => Ok(sample),
            other => Err(wrong(other)),
        }),
        SensorKind::Ultrasonic => run(context, move |t| match source.acquire(t).0 {
            Measurement::Ultrasonic(sample) => Ok(sample),
            other => Err(wrong(other)),
        }),
        SensorKind::Gnss => run(context, move |t| match source.acquire(t).0 {
            Measurement::Gnss(sample) => Ok(sample),
            other => Err(wrong(other)),
        }),
    }
}

//! The loop every driver runs.

use shm_types::{Payload, TruthSample};
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{ProcessContext, Publisher, Schedule};

use crate::sim::{truth_sample, SimSource};
use crate::stall::StallSwitch;

/// Publishes `acquire(t_ns)` at the process's configured rate until shutdown. `acquire` gets the
/// acquisition time (`CLOCK_MONOTONIC` ns), which becomes the sample's `header.sample_ns`.
pub fn run<T: Payload>(
    context: ProcessContext,
    mut acquire: impl FnMut(u64) -> T,
) -> anyhow::Result<()> {
    run_fallible(context, move |t_ns| Some(acquire(t_ns)))
}

/// [`run`] for a source that can fail: a tick whose `acquire` gives `None` publishes nothing
/// (the source has counted and logged why).
pub fn run_fallible<T: Payload>(
    context: ProcessContext,
    mut acquire: impl FnMut(u64) -> Option<T>,
) -> anyhow::Result<()> {
    let rate_hz = context
        .process
        .role
        .rate_hz()
        .ok_or_else(|| anyhow::anyhow!("process `{}` has no rate", context.name()))?;
    let mut publisher = Publisher::<T>::create(&context.bus)?;
    tracing::info!(service = publisher.service(), rate_hz, "publishing");
    let stall = StallSwitch::install()?;
    let mut stalled = false;
    let mut stalled_ticks = 0u64;
    let mut schedule = Schedule::new(monotonic_ns(), rate_hz);
    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Tick { .. } => {
                if stall.stalled() != stalled {
                    stalled = !stalled;
                    tracing::warn!(
                        stalled,
                        "publishing {}",
                        if stalled {
                            "stalled (SIGUSR1)"
                        } else {
                            "resumed (SIGUSR2)"
                        }
                    );
                }
                if stalled {
                    stalled_ticks += 1;
                    continue;
                }
                let t_ns = monotonic_ns();
                if let Some(mut sample) = acquire(t_ns) {
                    sample.header_mut().sample_ns = t_ns;
                    publisher.publish(sample)?;
                }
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
    tracing::info!(published = publisher.next_seq(), stalled_ticks, "done");
    Ok(())
}

/// Never sleeps past the end of `--duration`.
pub(crate) fn stop_bound(context: &ProcessContext, deadline_ns: u64) -> u64 {
    context
        .stop_at_ns
        .map_or(deadline_ns, |stop| deadline_ns.min(stop))
}

/// The `main` of the driver binary for `kind`: runs the configured source of that sensor.
pub fn main(kind: shmfusion_config::SensorKind) -> std::process::ExitCode {
    use shmfusion_config::{DeviceSource, Role};

    shmfusion_runtime::run(kind.name(), move |context| {
        let Role::Sensor(settings) = &context.process.role else {
            anyhow::bail!("process `{}` is not a sensor", context.name());
        };
        let settings = settings.clone();
        match settings.device.clone() {
            None => run_sim(context, kind, settings),
            Some(DeviceSource::Replay(replay)) => crate::replay::run(context, kind, &replay),
            Some(DeviceSource::Serial(serial)) => crate::serial::run(context, kind, &serial),
            Some(DeviceSource::I2c(i2c)) => crate::i2c::run(context, &i2c),
        }
    })
}

/// A simulated sensor; a simulated IMU also publishes the truth at each of its samples.
fn run_sim(
    context: ProcessContext,
    kind: shmfusion_config::SensorKind,
    settings: shmfusion_config::SensorSettings,
) -> anyhow::Result<()> {
    use shm_types::{ClimateSample, GnssFix, ImuSample, MagSample, RangeSample};
    use shmfusion_config::{sensor_channel, SensorKind};

    // The configuration pairs presets with their kinds; this guards hand-built settings, so
    // that every sample below is of the driver's payload type.
    let preset = settings.sim.preset;
    if preset.channel() != sensor_channel(kind) {
        anyhow::bail!(
            "preset `{}` simulates {}, not {}",
            preset.name(),
            preset.channel().name(),
            kind.name()
        );
    }
    let source = SimSource::new(
        context.name(),
        &settings.sim,
        settings.rate_hz,
        context.epoch_ns,
    );
    match kind {
        SensorKind::Imu => {
            let truth = Publisher::<TruthSample>::create(&context.bus)?;
            tracing::info!(service = truth.service(), "publishing the simulated truth");
            run_source::<ImuSample>(context, source, Some(truth))
        }
        SensorKind::Magnetometer => run_source::<MagSample>(context, source, None),
        SensorKind::Climate => run_source::<ClimateSample>(context, source, None),
        SensorKind::Ultrasonic => run_source::<RangeSample>(context, source, None),
        SensorKind::Gnss => run_source::<GnssFix>(context, source, None),
    }
}

/// Publishes the simulated samples of payload `T`, and the truth at each when `truth` is given.
fn run_source<T: Payload + shmfusion_sim::FromMeasurement>(
    context: ProcessContext,
    mut source: SimSource,
    mut truth: Option<Publisher<TruthSample>>,
) -> anyhow::Result<()> {
    run(context, move |t| {
        let (measurement, at) = source.acquire(t);
        if let Some(publisher) = truth.as_mut() {
            // A bus that fails here fails the sample's own publish next, which ends the driver.
            if let Err(e) = publisher.publish(truth_sample(&at, t)) {
                tracing::error!("cannot publish the truth: {e}");
            }
        }
        T::from_measurement(measurement).expect("the preset's channel was checked")
    })
}

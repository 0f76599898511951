//! The loop every driver runs.

use shm_types::Payload;
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{ProcessContext, Publisher, Schedule};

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
    use crate::sim::sensors::{self, motion_time};
    use shmfusion_config::{DeviceSource, Role, SensorKind};

    shmfusion_runtime::run(kind.name(), move |context| {
        let Role::Sensor(settings) = &context.process.role else {
            anyhow::bail!("process `{}` is not a sensor", context.name());
        };
        match settings.device.clone() {
            None => {}
            Some(DeviceSource::Replay(replay)) => {
                return crate::replay::run(context, kind, &replay)
            }
            Some(DeviceSource::Serial(serial)) => {
                return crate::serial::run(context, kind, &serial)
            }
            Some(DeviceSource::I2c(i2c)) => return crate::i2c::run(context, &i2c),
        }
        let epoch = context.epoch_ns;
        let at = move |t_ns| motion_time(epoch, t_ns);
        match kind {
            SensorKind::Imu => run(context, move |t| sensors::imu(at(t))),
            SensorKind::Magnetometer => run(context, move |t| sensors::magnetometer(at(t))),
            SensorKind::Climate => run(context, move |t| sensors::climate(at(t))),
            SensorKind::Ultrasonic => {
                let ranger = sensors::RangerSettings::default();
                run(context, move |t| sensors::ultrasonic(at(t), &ranger))
            }
            SensorKind::Gnss => run(context, move |t| sensors::gnss(at(t))),
        }
    })
}

//! The loop every driver runs, whatever its source: the schedule, the stamps, the stall switch,
//! the publish.

use shm_types::Payload;
use shmfusion_process::ProcessContext;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{Publisher, Schedule};

use crate::stall::StallSwitch;

/// Which instant a sample is stamped with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stamp {
    /// The schedule's tick: a sensor that samples on its own clock at exact instants, as the
    /// simulated ones do (the simulator computes the measurement at that instant). Whatever
    /// the driver's wake-up is late by then shows as the sample's age, not as its time.
    Scheduled,
    /// The moment the driver read the device: a polled chip, whose own sampling instant the
    /// driver cannot know any better.
    Read,
}

/// Publishes `acquire(t_ns)` at the process's configured rate until shutdown, stamped at the
/// scheduled instants ([`Stamp::Scheduled`]). `acquire` gets that time (`CLOCK_MONOTONIC` ns),
/// which becomes the sample's `header.sample_ns`.
pub fn run<T: Payload>(
    context: ProcessContext,
    mut acquire: impl FnMut(u64) -> T,
) -> anyhow::Result<()> {
    run_fallible(context, Stamp::Scheduled, move |t_ns| Some(acquire(t_ns)))
}

/// [`run`] for a source that can fail (a tick whose `acquire` gives `None` publishes nothing:
/// the source has counted and logged why), stamped as `stamp` says.
pub fn run_fallible<T: Payload>(
    context: ProcessContext,
    stamp: Stamp,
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
    let polled = match &context.process.role {
        shmfusion_config::Role::Sensor(sensor) => sensor.polled.as_ref(),
        _ => None,
    };
    let mut schedule = schedule(rate_hz, polled, context.epoch_ns, monotonic_ns());
    if let Some(polled) = polled {
        tracing::info!(
            cycle_ns = polled.cycle_ns,
            offsets_ns = ?polled.offsets_ns,
            start_ns = schedule.start_ns(),
            "sampling at the polling program's slots"
        );
    }
    context.ready();
    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Tick { deadline_ns, .. } => {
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
                let t_ns = match stamp {
                    Stamp::Scheduled => deadline_ns,
                    Stamp::Read => monotonic_ns(),
                };
                if let Some(mut sample) = acquire(t_ns) {
                    sample.header_mut().sample_ns = t_ns;
                    publisher.publish(sample)?;
                }
            }
            Due::Wait { deadline_ns } => {
                // A signal cuts the sleep short; the loop condition then sees it.
                context.sleep_until(deadline_ns);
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

/// The driver's schedule at `now_ns`: a fixed rate from now, or, for a sensor the polling
/// program polls, its slot offsets in every cycle, starting with the first cycle of the
/// pipeline's epoch not yet begun (so that every driver, and one restarted later, keeps the
/// program's phases relative to the others).
pub fn schedule(
    rate_hz: f64,
    polled: Option<&shmfusion_config::Polled>,
    epoch_ns: u64,
    now_ns: u64,
) -> Schedule {
    match polled {
        None => Schedule::new(now_ns, rate_hz),
        Some(p) => Schedule::phased(
            Schedule::cycle_start_after(epoch_ns, p.cycle_ns, now_ns),
            p.cycle_ns,
            p.offsets_ns.clone(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_config::Config;

    /// The example configuration, its program and its slot table as `plan-rates` wrote it.
    fn example() -> (Config, serde_json::Value) {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/examples");
        let config = Config::load(Some(std::path::Path::new(&format!(
            "{dir}/polling-program.toml"
        ))))
        .unwrap();
        let plan = std::fs::read_to_string(format!("{dir}/polling-plan.json")).unwrap();
        (config, serde_json::from_str(&plan).unwrap())
    }

    #[test]
    fn polled_drivers_sample_at_the_slot_times_of_the_table() {
        let (config, plan) = example();
        let slots = plan["program"].as_array().unwrap();
        let cycle_s = slots.len() as f64 / plan["best"]["f_sum2_hz"].as_f64().unwrap();
        let epoch = 1_000_000_000u64;
        // Started 3.2 cycles after the epoch: the schedule begins with cycle 4.
        let now = epoch + (3.2 * cycle_s * 1e9) as u64;
        let mut polled_sensors = 0;
        for (process, sensor) in config.sensors() {
            let Some(polled) = &sensor.polled else {
                continue;
            };
            polled_sensors += 1;
            let schedule = schedule(sensor.rate_hz, Some(polled), epoch, now);
            let times: Vec<f64> = slots
                .iter()
                .filter(|s| s["sensor"] == process.name.as_str())
                .map(|s| s["time_s"].as_f64().unwrap())
                .collect();
            assert!(!times.is_empty());
            // Every tick over 50 cycles is at epoch + cycle·c + time_s of one of its slots.
            for tick in 0..(50 * times.len() as u64) {
                let c = 4 + tick / times.len() as u64;
                let want = epoch as f64
                    + (c as f64 * cycle_s + times[(tick % times.len() as u64) as usize]) * 1e9;
                let got = schedule.deadline_of(tick) as f64;
                assert!(
                    (got - want).abs() <= 1.0,
                    "{}: tick {tick} at {got}, slot table says {want}",
                    process.name
                );
            }
            // Its mean rate is what the configuration tells every other process to expect.
            let mean_hz = 1e9 / schedule.period_ns() as f64;
            assert!((mean_hz - sensor.rate_hz).abs() < 1e-6, "{}", process.name);
        }
        assert_eq!(polled_sensors, 3);
        // A sensor the program leaves out runs at its own rate from now.
        let (_, gnss) = config.sensors().find(|(p, _)| p.name == "gnss").unwrap();
        let own = schedule(gnss.rate_hz, gnss.polled.as_ref(), epoch, now);
        assert_eq!(own.deadline_of(0), now);
        assert_eq!(own.period_ns(), 200_000_000);
    }
}

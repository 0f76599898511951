//! The fusion daemon: reads every sensor, runs the estimators on a fixed-rate loop of absolute
//! deadlines and publishes the fused state.
//!
//! Between ticks it sleeps in a WaitSet and drains samples as they arrive (so their queue never
//! overflows); at each tick it feeds the waiting samples to the estimators and publishes. On exit
//! it prints one JSON line with its tick counts, for `shmfusion up` and the tests.

mod admission;
mod bench_probe;
mod complementary_stage;
mod inputs;

use std::process::ExitCode;

use nalgebra::Vector3;
use shm_types::{FusedState, ImuSample};
use shmfusion_config::Role;
use shmfusion_estimators::plausibility::{within, ImuLimits, MAX_MAGNETIC_FIELD_UT};
use shmfusion_runtime::clock::{monotonic_ns, seconds_between};
use shmfusion_runtime::inbox::Wake;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{Inbox, ProcessContext, Publisher, Schedule};

use complementary_stage::ComplementaryStage;
use inputs::{drain, Inputs, MAX_PENDING_IMU};

fn main() -> ExitCode {
    shmfusion_runtime::run("fusion", run)
}

fn run(mut context: ProcessContext) -> anyhow::Result<()> {
    let Role::Fusion(settings) = context.process.role.clone() else {
        anyhow::bail!("process `{}` is not a fusion daemon", context.name());
    };
    let inputs = Inputs::subscribe(&context.bus, &context.config)?;
    let mut publisher = Publisher::<FusedState>::create(&context.bus)?;
    let mut complementary = ComplementaryStage::new("complementary", &settings.complementary);
    let inbox = Inbox::new(&context.shutdown)?;
    let limits = ImuLimits::default();

    let start_ns = monotonic_ns();
    context.count_duration_from(start_ns);
    let mut schedule = Schedule::new(start_ns, settings.rate_hz);
    let mut pending: Vec<ImuSample> = Vec::with_capacity(MAX_PENDING_IMU);
    let mut dropped_imu = 0u64;
    let mut refused_imu = 0u64;
    let mut last_tick_ns = start_ns;
    let mut probe = bench_probe::Probe::new();
    tracing::info!(
        rate_hz = settings.rate_hz,
        service = publisher.service(),
        "fusing"
    );

    // Drains every input into the estimator's queues; returns nothing, bounded work.
    let mut take_samples = |inputs: &Inputs,
                            complementary: &mut ComplementaryStage,
                            pending: &mut Vec<ImuSample>|
     -> anyhow::Result<()> {
        for input in &inputs.imu {
            drain(
                input,
                |s| {
                    limits.accepts(
                        &Vector3::from(s.specific_force_m_s2),
                        &Vector3::from(s.angular_rate_rad_s),
                    )
                },
                |s| {
                    if pending.len() == MAX_PENDING_IMU {
                        pending.remove(0);
                        dropped_imu += 1;
                    }
                    pending.push(*s);
                },
            )?;
        }
        for input in &inputs.magnetometer {
            drain(
                input,
                |s| within(&Vector3::from(s.field_ut), MAX_MAGNETIC_FIELD_UT),
                |s| complementary.magnetometer(s),
            )?;
        }
        // Not used by the complementary filter yet; drained for their freshness and rejects.
        for input in &inputs.climate {
            drain(
                input,
                |s| s.temperature_c.is_finite() && s.pressure_pa > 0.0,
                |_| {},
            )?;
        }
        for input in &inputs.ultrasonic {
            drain(input, |s| s.distance_m.is_finite(), |_| {})?;
        }
        for input in &inputs.gnss {
            drain(
                input,
                |s| s.latitude_rad.is_finite() && s.longitude_rad.is_finite(),
                |_| {},
            )?;
        }
        Ok(())
    };

    // Keeps every input's wake-up listener attached for the whole loop.
    let _guards = inputs.watch(&inbox)?;
    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Wait { deadline_ns } => {
                let deadline_ns = context
                    .stop_at_ns
                    .map_or(deadline_ns, |s| deadline_ns.min(s));
                if inbox.wait_until(deadline_ns)? == Wake::News {
                    take_samples(&inputs, &mut complementary, &mut pending)?;
                }
            }
            Due::Tick { tick, deadline_ns } => {
                probe.tick(deadline_ns, monotonic_ns());
                take_samples(&inputs, &mut complementary, &mut pending)?;
                // The state of this tick is the estimate at its deadline: samples taken after it
                // (the tick ran late) wait for the next tick.
                pending.sort_by_key(|s| s.header.sample_ns);
                let due = pending.partition_point(|s| s.header.sample_ns <= deadline_ns);
                let newest_used_ns = pending[..due].last().map(|s| s.header.sample_ns);
                let (used, refused) = complementary.run(&pending[..due]);
                refused_imu += refused;
                pending.drain(..due);
                let now = monotonic_ns();
                last_tick_ns = deadline_ns;
                let status = used | inputs.status_bits(now);
                inputs.log_refusals(now);
                if let Some(state) = complementary.state(tick, deadline_ns, status) {
                    probe.published(newest_used_ns, publisher.publish(state)?);
                }
            }
        }
    }
    probe.finish(&schedule, start_ns, monotonic_ns());
    // Wall time from the first deadline to the stop, measured apart from the schedule, so the
    // tick count can be checked against it: a loop that drifts runs fewer ticks than it should.
    let summary = serde_json::json!({
        "process": context.name(),
        "ticks_run": schedule.ticks_run(),
        "ticks_skipped": schedule.ticks_skipped(),
        "wall_s": seconds_between(start_ns, monotonic_ns()),
        "last_deadline_s": seconds_between(start_ns, last_tick_ns),
        "rate_hz": settings.rate_hz,
        "published": publisher.next_seq(),
        "imu_dropped": dropped_imu,
        "imu_refused": refused_imu,
        "refused_inputs": inputs.refusals_json(),
    });
    println!("{summary}");
    Ok(())
}

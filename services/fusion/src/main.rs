//! The fusion daemon: reads every sensor, runs the configured estimators (the engine of
//! `shmfusion-estimators`, the same code offline replay runs) on a fixed-rate loop of absolute
//! deadlines, and publishes each estimator's fused state on its own service.
//!
//! Between ticks it sleeps in a WaitSet and drains samples as they arrive (so their queue never
//! overflows); at each tick it hands the engine the samples up to the tick's deadline and
//! advances it to the deadline, which yields every estimator tick that fell due. On exit it
//! prints one JSON line with its tick counts, for `shmfusion up` and the tests.

mod admission;
mod bench_probe;
mod cadence;
mod inputs;

use std::process::ExitCode;

use shm_types::{FixedName, FusedState, ImuSample};
use shmfusion_config::Role;
use shmfusion_estimators::engine::{Engine, Output, Sensor};
use shmfusion_fusion::{fused, samples, setup};
use shmfusion_runtime::clock::{monotonic_ns, seconds_between};
use shmfusion_runtime::inbox::Wake;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{Inbox, ProcessContext, Publisher};

use inputs::{drain, Inputs, MAX_PENDING_IMU};

fn main() -> ExitCode {
    shmfusion_runtime::run("fusion", run)
}

/// One estimator's output service.
struct EstimatorService {
    name: FixedName,
    publisher: Publisher<FusedState>,
}

fn run(mut context: ProcessContext) -> anyhow::Result<()> {
    let Role::Fusion(settings) = context.process.role.clone() else {
        anyhow::bail!("process `{}` is not a fusion daemon", context.name());
    };
    // Subscribed first: the drivers start after the daemon, and what they publish before it
    // subscribes is lost to it (subscribing after the outputs delayed the LNS's first state by
    // a second in the debug build).
    // Samples queued meanwhile wait for the loop's first tick, which shows as the tail of the
    // bench's hops (milliseconds per service opened below).
    let inputs = Inputs::subscribe(&context.bus, &context.config)?;
    let mut engine = Engine::new(&setup::engine_settings(&context.config, &settings)?)?;
    let mut outputs = settings
        .estimators
        .iter()
        .map(|e| {
            Ok(EstimatorService {
                name: FixedName::new(&e.name),
                publisher: Publisher::<FusedState>::create_for(&context.bus, &e.name)?,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let inbox = Inbox::new(&context.shutdown)?;

    let mut schedule =
        cadence::schedule(&context.config, &settings, context.epoch_ns, monotonic_ns());
    let start_ns = schedule.start_ns();
    let loop_rate_hz = cadence::rate_hz(&schedule);
    if context.config.polling.is_some() {
        tracing::info!(
            rate_hz = loop_rate_hz,
            start_ns,
            "ticking in step with the polling program's cycle"
        );
    }
    context.count_duration_from(start_ns);
    engine.start(samples::seconds(start_ns));
    let mut pending: Vec<ImuSample> = Vec::with_capacity(MAX_PENDING_IMU);
    let mut produced: Vec<Output> = Vec::new();
    let mut dropped_imu = 0u64;
    let mut last_tick_ns = start_ns;
    let mut probe = bench_probe::Probe::new();
    for (output, estimator) in outputs.iter().zip(&settings.estimators) {
        tracing::info!(
            estimator = estimator.name,
            kind = estimator.method.kind_name(),
            rate_hz = estimator.rate_hz,
            service = output.publisher.service(),
            "fusing"
        );
    }

    // Keeps every input's wake-up listener attached for the whole loop.
    let watches = inputs.watch(&inbox)?;

    // Drains every input: IMU samples wait in `pending` for their tick (bounded: a flood drops
    // the oldest, counted), the slower sensors go to the engine's queue at once. The engine
    // checks every sample itself, so the drain accepts all of them here.
    let mut take_samples = |inputs: &Inputs,
                            engine: &mut Engine,
                            pending: &mut Vec<ImuSample>|
     -> anyhow::Result<()> {
        let inbox = watches.inbox;
        for (input, guard) in inputs.imu.iter().zip(&watches.imu) {
            drain(
                input,
                (inbox, guard),
                |_| true,
                |s| {
                    if pending.len() == MAX_PENDING_IMU {
                        pending.remove(0);
                        dropped_imu += 1;
                    }
                    pending.push(*s);
                },
            )?;
        }
        for (input, guard) in inputs.magnetometer.iter().zip(&watches.magnetometer) {
            drain(
                input,
                (inbox, guard),
                |_| true,
                |s| engine.push(samples::magnetometer(s)),
            )?;
        }
        for (input, guard) in inputs.climate.iter().zip(&watches.climate) {
            drain(
                input,
                (inbox, guard),
                |_| true,
                |s| engine.push(samples::climate(s)),
            )?;
        }
        for (input, guard) in inputs.ultrasonic.iter().zip(&watches.ultrasonic) {
            drain(
                input,
                (inbox, guard),
                |_| true,
                |s| engine.push(samples::range(s)),
            )?;
        }
        for (input, guard) in inputs.gnss.iter().zip(&watches.gnss) {
            drain(
                input,
                (inbox, guard),
                |_| true,
                |s| engine.push(samples::gnss(s)),
            )?;
        }
        Ok(())
    };

    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Wait { deadline_ns } => {
                let deadline_ns = context
                    .stop_at_ns
                    .map_or(deadline_ns, |s| deadline_ns.min(s));
                if inbox.wait_until(deadline_ns)? == Wake::News {
                    take_samples(&inputs, &mut engine, &mut pending)?;
                }
            }
            Due::Tick { deadline_ns, .. } => {
                probe.tick(deadline_ns, monotonic_ns());
                take_samples(&inputs, &mut engine, &mut pending)?;
                // The states of this tick are the estimates at its deadline: samples taken after
                // it (the tick ran late) wait for the next tick.
                pending.sort_by_key(|s| s.header.sample_ns);
                let due = pending.partition_point(|s| s.header.sample_ns <= deadline_ns);
                let newest_used_ns = pending[..due].last().map(|s| s.header.sample_ns);
                for sample in pending.drain(..due) {
                    engine.push(samples::imu(&sample));
                }
                produced.clear();
                engine.advance_to(samples::seconds(deadline_ns), &mut produced);
                last_tick_ns = deadline_ns;
                // What the inputs know beyond the engine: a sensor silent on the bus, or
                // samples refused before they were samples at all.
                let now = monotonic_ns();
                let input_bits = inputs.status_bits(now);
                inputs.log_refusals(now);
                for output in &produced {
                    let target = &mut outputs[output.estimator];
                    // The tick's time on the monotonic clock, exactly (the engine's f64
                    // seconds would round it).
                    let tick_ns = start_ns
                        + (output.tick as f64 * 1e9 / settings.estimators[output.estimator].rate_hz)
                            .round() as u64;
                    let mut state = fused::fused_state(&target.name, output, tick_ns);
                    state.status |= input_bits;
                    probe.published(newest_used_ns, target.publisher.publish(state)?);
                }
            }
        }
    }
    probe.finish(&schedule, start_ns, monotonic_ns());
    // Wall time from the first deadline to the stop, measured apart from the schedule, so the
    // tick count can be checked against it: a loop that drifts runs fewer ticks than it should.
    let counts = engine.sample_counts();
    let per_sensor: serde_json::Map<_, _> = Sensor::ALL
        .iter()
        .map(|s| {
            let c = counts[s.index()];
            (
                s.name().to_string(),
                serde_json::json!({
                    "accepted": c.accepted, "rejected": c.rejected,
                    "filtered": c.filtered, "late": c.late,
                }),
            )
        })
        .collect();
    let estimators: Vec<_> = outputs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let c = engine.estimator_counts(i).unwrap_or_default();
            serde_json::json!({
                "estimator": o.name.as_str(),
                "service": o.publisher.service(),
                "published": o.publisher.next_seq(),
                "silent_ticks": c.silent_ticks,
                "refused": c.refused,
                "resets": c.resets,
            })
        })
        .collect();
    let summary = serde_json::json!({
        "process": context.name(),
        "ticks_run": schedule.ticks_run(),
        "ticks_skipped": schedule.ticks_skipped(),
        "wall_s": seconds_between(start_ns, monotonic_ns()),
        "last_deadline_s": seconds_between(start_ns, last_tick_ns),
        "rate_hz": loop_rate_hz,
        "published": outputs.iter().map(|o| o.publisher.next_seq()).sum::<u64>(),
        "estimators": estimators,
        "samples": per_sensor,
        "imu_dropped": dropped_imu,
        "imu_refused": engine.sample_counts()[Sensor::Imu.index()].rejected,
        "refused_inputs": inputs.refusals_json(),
    });
    println!("{summary}");
    Ok(())
}

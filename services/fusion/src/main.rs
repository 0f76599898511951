//! The fusion daemon: reads every sensor, runs the configured estimators (the engine of
//! `shmfusion-estimators`, the same code offline replay runs) on a fixed-rate loop of absolute
//! deadlines, and publishes each estimator's fused state on its own service.
//!
//! Between ticks it sleeps in a WaitSet and drains samples as they arrive (so their queue never
//! overflows); at each tick it hands the engine the samples up to the tick's deadline and
//! advances it to the deadline, which yields every estimator tick that fell due. The ticks
//! follow the IMU's phase ([`cadence`]), so a state is published within a hop of the IMU sample
//! it holds. After a stall only the newest tick's states are published: the ticks the daemon
//! could not run in time are skipped and counted, never sent late in a burst. On exit it prints
//! one JSON line with its tick counts, for `shmfusion up` and the tests.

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
use shmfusion_runtime::{Inbox, ProcessContext, Publisher};

use cadence::{Cadence, Step};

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
    // The drivers start only when this daemon reports ready, just before its loop, so nothing
    // is queued for it meanwhile and nothing published is lost to it.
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

    let mut cadence = Cadence::new(&context.config, &settings, context.epoch_ns, monotonic_ns());
    let start_ns = cadence.schedule().start_ns();
    // Tick 0 of the estimators; it moves with the IMU's phase.
    let mut origin_ns = start_ns;
    let loop_rate_hz = cadence.rate_hz();
    let loop_period_ns = cadence.schedule().period_ns();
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
    let mut imu_times = ImuTimes::default();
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
                            pending: &mut Vec<ImuSample>,
                            cadence: &mut Cadence|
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
                    cadence.saw_imu(s.header.sample_ns);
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

    context.ready();
    while !context.should_stop() {
        match cadence.step(monotonic_ns()) {
            Step::Wait { until_ns } => {
                if inbox.wait_until(context.bounded(until_ns))? == Wake::News {
                    take_samples(&inputs, &mut engine, &mut pending, &mut cadence)?;
                }
            }
            Step::Tick { deadline_ns } => {
                probe.tick(deadline_ns, monotonic_ns());
                take_samples(&inputs, &mut engine, &mut pending, &mut cadence)?;
                // The states of this tick are the estimates at its deadline: samples taken after
                // it (the tick ran late) wait for the next tick.
                pending.sort_by_key(|s| s.header.sample_ns);
                let due = pending.partition_point(|s| s.header.sample_ns <= deadline_ns);
                imu_times.next_tick();
                for sample in pending.drain(..due) {
                    imu_times.pushed(sample.header.sample_ns);
                    engine.push(samples::imu(&sample));
                }
                // Estimator ticks of earlier loop ticks that did not run (the daemon was
                // stopped or starved) are passed over: only this tick's states are published.
                engine.skip_ticks_through(tick_time_s(deadline_ns - loop_period_ns));
                produced.clear();
                engine.advance_to(tick_time_s(deadline_ns), &mut produced);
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
                    let tick_ns = origin_ns
                        + (output.tick as f64 * 1e9 / settings.estimators[output.estimator].rate_hz)
                            .round() as u64;
                    let mut state = fused::fused_state(&target.name, output, tick_ns);
                    state.status |= input_bits;
                    state.imu_sample_ns = imu_times.newest_at(tick_ns).unwrap_or(0);
                    let published_ns = target.publisher.publish(state)?;
                    probe.published(imu_times.newest_at(tick_ns), published_ns);
                }
                if let Some(delta_ns) = cadence.follow() {
                    origin_ns = (origin_ns as i64 + delta_ns) as u64;
                    engine.shift_origin(delta_ns as f64 * 1e-9);
                }
            }
        }
    }
    let schedule = cadence.schedule();
    probe.finish(schedule, start_ns, monotonic_ns());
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
                "skipped_ticks": c.skipped_ticks,
                "gap_restarts": c.gap_restarts,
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
        "following_imu": cadence.following_imu(),
        "published": outputs.iter().map(|o| o.publisher.next_seq()).sum::<u64>(),
        "estimators": estimators,
        "samples": per_sensor,
        "imu_dropped": dropped_imu,
        "imu_refused": engine.sample_counts()[Sensor::Imu.index()].rejected,
        "refused_inputs": inputs.refusals_json(),
        "received_inputs": inputs.reception_json(),
    });
    println!("{summary}");
    Ok(())
}

/// The engine's time of the loop tick at `deadline_ns`. The estimators' ticks are the engine's
/// origin plus whole periods in f64 seconds, which land within a few picoseconds of the loop's
/// integer deadlines, on either side: half a nanosecond more makes every estimator tick of this
/// loop tick fall due at it, and takes no sample early (sample times are whole nanoseconds, and
/// the IMU samples handed over are those up to the deadline itself).
fn tick_time_s(deadline_ns: u64) -> f64 {
    samples::seconds(deadline_ns) + 0.5e-9
}

/// The sample times of the IMU samples handed to the engine, for the states' `imu_sample_ns`:
/// the newest before each output's tick.
#[derive(Default)]
struct ImuTimes {
    /// Newest of the ticks before this one.
    before: Option<u64>,
    /// This tick's, ascending.
    this_tick: Vec<u64>,
}

impl ImuTimes {
    fn next_tick(&mut self) {
        if let Some(&newest) = self.this_tick.last() {
            self.before = Some(newest);
        }
        self.this_tick.clear();
    }

    fn pushed(&mut self, sample_ns: u64) {
        self.this_tick.push(sample_ns);
    }

    /// The newest IMU sample time at or before `t_ns`.
    fn newest_at(&self, t_ns: u64) -> Option<u64> {
        let n = self.this_tick.partition_point(|&s| s <= t_ns);
        n.checked_sub(1).map(|i| self.this_tick[i]).or(self.before)
    }
}

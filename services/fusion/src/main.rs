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
mod pending;
mod summary;

use std::process::ExitCode;

use shm_types::{FixedName, FusedState};
use shmfusion_config::Role;
use shmfusion_estimators::engine::{Engine, Output};
use shmfusion_fusion::samples::{self, EngineSample};
use shmfusion_fusion::{fused, setup};
use shmfusion_process::ProcessContext;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::inbox::Wake;
use shmfusion_runtime::{Inbox, Publisher, WaitParts};

use cadence::{Cadence, Step};
use inputs::{Admitted, Inputs};
use pending::PendingImu;

fn main() -> ExitCode {
    shmfusion_process::run("fusion", run)
}

/// One estimator's output service.
pub struct EstimatorService {
    pub name: FixedName,
    pub publisher: Publisher<FusedState>,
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
    for (output, estimator) in outputs.iter().zip(&settings.estimators) {
        tracing::info!(
            estimator = estimator.name,
            kind = estimator.method.kind_name(),
            rate_hz = estimator.rate_hz,
            service = output.publisher.service(),
            "fusing"
        );
    }
    let wait_parts = WaitParts::new()?;
    let inbox = Inbox::new(&wait_parts, &context.shutdown)?;

    let mut cadence = Cadence::new(&context.config, &settings, context.epoch_ns, monotonic_ns());
    let start_ns = cadence.schedule().start_ns();
    // Tick 0 of the estimators; it moves with the IMU's phase.
    let mut origin_ns = start_ns;
    let loop_period_ns = cadence.schedule().period_ns();
    if context.config.polling.is_some() {
        tracing::info!(
            rate_hz = cadence.rate_hz(),
            start_ns,
            "ticking in step with the polling program's cycle"
        );
    }
    context.count_duration_from(start_ns);
    engine.start(samples::seconds(start_ns));
    let mut pending = PendingImu::default();
    let mut produced: Vec<Output> = Vec::new();
    let mut last_tick_ns = start_ns;
    let mut probe = bench_probe::Probe::new();

    // Keeps every input's wake-up listener attached for the whole loop.
    let watches = inputs.watch(&inbox)?;

    // Drains every input: IMU samples wait in `pending` for their tick, the slower sensors go
    // to the engine's queue at once.
    let take_samples = |engine: &mut Engine,
                        pending: &mut PendingImu,
                        cadence: &mut Cadence|
     -> anyhow::Result<()> {
        inputs.drain_all(&watches, &mut |admitted| match admitted {
            Admitted::Imu(s) => {
                cadence.saw_imu(s.header.sample_ns);
                pending.push(s);
            }
            Admitted::Engine(sample) => engine.push(sample),
        })?;
        Ok(())
    };

    context.ready();
    while !context.should_stop() {
        match cadence.step(monotonic_ns()) {
            Step::Wait { until_ns } => {
                if inbox.wait_until(context.bounded(until_ns))? == Wake::News {
                    take_samples(&mut engine, &mut pending, &mut cadence)?;
                }
            }
            Step::Tick { deadline_ns } => {
                probe.tick(deadline_ns, monotonic_ns());
                take_samples(&mut engine, &mut pending, &mut cadence)?;
                // The states of this tick are the estimates at its deadline: samples taken after
                // it (the tick ran late) wait for the next tick.
                pending.take_due(deadline_ns, |s| engine.push(s.engine_sample()));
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
                    let imu_sample_ns = pending.newest_taken_at(tick_ns);
                    state.imu_sample_ns = imu_sample_ns.unwrap_or(0);
                    let published_ns = target.publisher.publish(state)?;
                    probe.published(imu_sample_ns, published_ns);
                }
                if let Some(delta_ns) = cadence.follow() {
                    origin_ns = (origin_ns as i64 + delta_ns) as u64;
                    engine.shift_origin(delta_ns as f64 * 1e-9);
                }
            }
        }
    }
    let stop_ns = monotonic_ns();
    probe.finish(cadence.schedule(), start_ns, stop_ns);
    let report = summary::Run {
        process: context.name(),
        cadence: &cadence,
        start_ns,
        stop_ns,
        last_tick_ns,
        engine: &engine,
        outputs: &outputs,
        inputs: &inputs,
        imu_dropped: pending.dropped,
    };
    println!("{}", report.json());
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

//! The controller stub: at its own fixed rate it takes the newest fused state, computes a
//! level-and-heading hold, publishes the command, and records how old the state it acted on was.
//! It reads at its own pace rather than on every state, as a real control loop does.

mod command;

use std::process::ExitCode;

use shm_types::{ControllerCommand, FusedState};
use shmfusion_config::Role;
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{ProcessContext, Publisher, Schedule, Subscriber};

fn main() -> ExitCode {
    shmfusion_runtime::run("controller", run)
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Controller(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a controller", context.name());
    };
    let fusion_rate = context
        .config
        .estimator(&settings.estimator)
        .map_or(settings.rate_hz, |(_, estimator)| estimator.rate_hz);
    // A state older than three of the estimator's periods (at least 50 ms) is not acted on.
    let max_age_ns = ((3e9 / fusion_rate) as u64).max(50_000_000);
    // Read at the controller's own rate: a polling subscriber, which the fusion daemon's
    // publisher sends no wake-ups.
    let states = Subscriber::<FusedState>::polling(&context.bus, &settings.estimator)?;
    let mut commands = Publisher::<ControllerCommand>::create(&context.bus)?;
    let mut schedule = Schedule::new(monotonic_ns(), settings.rate_hz);
    let mut newest: Option<FusedState> = None;
    let mut ages = command::AgeStats::default();
    // The same ages as a histogram, for `shmfusion bench` (inert otherwise).
    let mut age_series = shmfusion_runtime::bench::Series::new("state_age");

    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Wait { deadline_ns } => {
                sleep_until_ns(
                    context
                        .stop_at_ns
                        .map_or(deadline_ns, |s| deadline_ns.min(s)),
                );
            }
            Due::Tick { .. } => {
                if let Some(state) = states.latest()? {
                    newest = Some(state);
                }
                let now = monotonic_ns();
                let mut cmd = command::compute(newest.as_ref(), now, max_age_ns);
                cmd.header.sample_ns = now;
                if cmd.state_valid {
                    ages.record(cmd.state_age_ns);
                    age_series.record(cmd.state_age_ns);
                }
                commands.publish(cmd)?;
            }
        }
    }
    println!(
        "{}",
        serde_json::json!({
            "process": context.name(),
            "commands": commands.next_seq(),
            "acted_on_valid_state": ages.count,
            "state_age_mean_ns": ages.mean_ns(),
            "state_age_max_ns": ages.max_ns,
        })
    );
    Ok(())
}

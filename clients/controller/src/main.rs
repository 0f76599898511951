//! The controller stub: computes a level-and-heading hold from its estimator's fused state,
//! publishes the command, and records how old the state it acted on was.
//!
//! With `trigger = "state"` (the default) it is woken by every new state (an iceoryx2 listener
//! on the fused service, as the fusion daemon is woken by its sensors) and answers it at once,
//! so a command follows its IMU sample by a few hops. A watchdog at `rate_hz` keeps commanding
//! while no fresh state comes: a stop, since the newest state is then too old to act on. With
//! `trigger = "rate"` it runs on its own fixed-rate loop and acts on the newest state, as a
//! polling control loop does.

mod command;

use std::process::ExitCode;

use shm_types::{ControllerCommand, FusedState};
use shmfusion_config::{Role, Trigger};
use shmfusion_process::ProcessContext;
use shmfusion_runtime::bench::{AgeSeries, Series};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{Inbox, Publisher, Schedule, Subscriber, WaitParts};

fn main() -> ExitCode {
    shmfusion_process::run("controller", run)
}

/// What the controller keeps between commands.
struct Loop {
    commands: Publisher<ControllerCommand>,
    newest: Option<FusedState>,
    max_age_ns: u64,
    ages: command::AgeStats,
    /// The same ages as a histogram, and IMU sample to command, for `shmfusion bench` (inert
    /// otherwise).
    age_series: Series,
    sample_to_command: AgeSeries,
}

impl Loop {
    /// Computes and publishes the command for the newest state at this instant; `fresh` when
    /// that state is new since the last command (only those count in the age statistics: a
    /// watchdog's repeat of an older state's command is not a reaction to it).
    fn command(&mut self, fresh: bool) -> anyhow::Result<()> {
        let now = monotonic_ns();
        let mut cmd = command::compute(self.newest.as_ref(), now, self.max_age_ns);
        cmd.header.sample_ns = now;
        let fresh = fresh && cmd.state_valid;
        if fresh {
            self.ages.record(cmd.state_age_ns);
            self.age_series.record(cmd.state_age_ns);
        }
        let published_ns = self.commands.publish(cmd)?;
        if fresh && cmd.imu_sample_ns > 0 {
            self.sample_to_command
                .record(cmd.imu_sample_ns, published_ns);
        }
        Ok(())
    }
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Controller(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a controller", context.name());
    };
    let fusion_rate = context
        .config
        .estimator(&settings.estimator)
        .map_or(settings.rate_hz, |(_, estimator)| estimator.rate_hz);
    let mut state = Loop {
        commands: Publisher::<ControllerCommand>::create(&context.bus)?,
        newest: None,
        // A stale state (the one rule: three of the estimator's periods, at least 50 ms) is
        // not acted on.
        max_age_ns: shm_types::rules::stale_after_ns(
            fusion_rate,
            shm_types::rules::STALE_AFTER_PERIODS,
        ),
        ages: command::AgeStats::default(),
        age_series: Series::new("state_age"),
        sample_to_command: AgeSeries::new("sample_to_command"),
    };
    match settings.trigger {
        Trigger::State => {
            on_every_state(&context, &settings.estimator, settings.rate_hz, &mut state)?
        }
        Trigger::Rate => at_own_rate(&context, &settings.estimator, settings.rate_hz, &mut state)?,
    }
    println!(
        "{}",
        serde_json::json!({
            "process": context.name(),
            "trigger": settings.trigger.name(),
            "commands": state.commands.next_seq(),
            "acted_on_valid_state": state.ages.count,
            "state_age_mean_ns": state.ages.mean_ns(),
            "state_age_max_ns": state.ages.max_ns,
        })
    );
    Ok(())
}

/// `trigger = "state"`: a command per new state, and the watchdog's stops in between.
fn on_every_state(
    context: &ProcessContext,
    estimator: &str,
    rate_hz: f64,
    state: &mut Loop,
) -> anyhow::Result<()> {
    let states = Subscriber::<FusedState>::create(&context.bus, estimator)?;
    let wait_parts = WaitParts::new()?;
    let inbox = Inbox::new(&wait_parts, &context.shutdown)?;
    let watch = states.watch_in(&inbox)?;
    let watchdog_ns = (1e9 / rate_hz) as u64;
    // The watchdog runs from the newest command: while states come, it never fires.
    let mut watchdog_at = monotonic_ns() + watchdog_ns;
    context.ready();
    while !context.should_stop() {
        inbox.wait_until(context.bounded(watchdog_at))?;
        let mut fresh = None;
        states.drain_woken(&inbox, &watch, |s| fresh = Some(*s))?;
        if let Some(s) = fresh {
            state.newest = Some(s);
        } else if monotonic_ns() < watchdog_at {
            continue; // a signal, or news already taken
        }
        state.command(fresh.is_some())?;
        watchdog_at = monotonic_ns() + watchdog_ns;
    }
    Ok(())
}

/// `trigger = "rate"`: a command every period, on the newest state.
fn at_own_rate(
    context: &ProcessContext,
    estimator: &str,
    rate_hz: f64,
    state: &mut Loop,
) -> anyhow::Result<()> {
    // Read at the controller's own rate: a polling subscriber, which the fusion daemon's
    // publisher sends no wake-ups.
    let states = Subscriber::<FusedState>::polling(&context.bus, estimator)?;
    let mut schedule = Schedule::new(monotonic_ns(), rate_hz);
    context.ready();
    while !context.should_stop() {
        match schedule.due(monotonic_ns()) {
            Due::Wait { deadline_ns } => {
                context.sleep_until(deadline_ns);
            }
            Due::Tick { .. } => {
                let fresh = states.latest()?;
                if fresh.is_some() {
                    state.newest = fresh;
                }
                state.command(fresh.is_some())?;
            }
        }
    }
    Ok(())
}

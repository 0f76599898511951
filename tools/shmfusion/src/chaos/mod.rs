//! `shmfusion chaos ACTION TARGET`: fault injection against a running `shmfusion up`, found by
//! its prefix through the state file `up` keeps ([`crate::up::state`]).
//!
//! | action | what happens to TARGET |
//! |---|---|
//! | `kill` | SIGKILL, as a crash; `up` restarts it with backoff |
//! | `stop` | SIGSTOP, then SIGCONT after `--duration` (default 1 s): frozen, alive |
//! | `stall` | a sensor driver stops publishing for `--duration` but keeps running (SIGUSR1, then SIGUSR2; see the drivers' `stall` module) |
//! | `flood` | an extra publisher on the sensor's service sends plausible simulated samples at `--rate` (default 100 × nominal) for `--duration` |
//! | `corrupt` | an extra publisher sends corrupt samples at `--rate` (default nominal) for `--duration`: NaN, infinity, out of range, duplicated sequence number and time going backwards, in turn |
//!
//! Prints one JSON line saying what it did, with the `CLOCK_MONOTONIC` time of the fault
//! (`at_ns`), so that a test can measure how long detection took.

mod inject;
mod signal;

use std::process::ExitCode;

use shmfusion_config::{Config, Role};
use shmfusion_process::context::EXIT_CONFIG;

use crate::up::state::{parent_pid, UpState};

/// Default length of stop, stall, flood and corrupt, seconds.
const DEFAULT_DURATION_S: f64 = 1.0;
/// Default flood rate as a multiple of the nominal rate.
const DEFAULT_FLOOD_FACTOR: f64 = 100.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Action {
    Kill,
    Stop,
    Stall,
    Flood,
    Corrupt,
}

impl Action {
    /// As written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Action::Kill => "kill",
            Action::Stop => "stop",
            Action::Stall => "stall",
            Action::Flood => "flood",
            Action::Corrupt => "corrupt",
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct ChaosArgs {
    /// What to do to the target.
    #[arg(value_enum)]
    pub action: Action,
    /// The process to act on, by its name in the configuration (e.g. imu, fusion, logger).
    pub target: String,
    /// Prefix of the running pipeline (default: the embedded configuration's prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Publishing rate of flood and corrupt, Hz.
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// How long stop, stall, flood and corrupt last, seconds (default 1).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
}

pub fn run(args: ChaosArgs) -> ExitCode {
    match chaos(&args) {
        Ok(report) => {
            println!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            crate::usage_error(&format!(
                "chaos {} {}: {e:#}",
                args.action.name(),
                args.target
            ));
            ExitCode::from(EXIT_CONFIG)
        }
    }
}

/// Everything an action needs about its target.
pub struct Target<'a> {
    pub state: &'a UpState,
    pub config: &'a Config,
    pub name: &'a str,
    pub pid: u32,
}

fn chaos(args: &ChaosArgs) -> anyhow::Result<serde_json::Value> {
    // In range, so that no period or end time overflows (issue 13: `--duration 1e300`
    // overflowed the end time and returned at once, having published nothing).
    use shmfusion_config::limits::{duration_rule, is_duration, is_rate, rate_rule, show};
    if let Some(rate) = args.rate.filter(|r| !is_rate(*r)) {
        anyhow::bail!("--rate {}: {}", show(rate), rate_rule());
    }
    if let Some(duration) = args.duration.filter(|d| !is_duration(*d)) {
        anyhow::bail!("--duration {}: {}", show(duration), duration_rule());
    }
    let prefix = match &args.prefix {
        Some(p) => p.clone(),
        None => Config::load(None)?.prefix,
    };
    let state = UpState::read(&prefix)?;
    let config = Config::load(state.config.as_deref())?;
    let child = state.child(&args.target)?;
    let pid = child.pid.ok_or_else(|| {
        anyhow::anyhow!(
            "`{}` is not running right now (it waits for a restart)",
            args.target
        )
    })?;
    // The pid must still be a child of that `up`, or it was reused by an unrelated process.
    if parent_pid(pid) != Some(state.up_pid) {
        anyhow::bail!(
            "pid {pid} of `{}` is no longer a child of `shmfusion up` (pid {}): the state file is out of date",
            args.target,
            state.up_pid
        );
    }
    let target = Target {
        state: &state,
        config: &config,
        name: &args.target,
        pid,
    };
    let duration_s = args.duration.unwrap_or(DEFAULT_DURATION_S);
    let mut report = match args.action {
        Action::Kill => signal::kill(&target)?,
        Action::Stop => signal::stop(&target, duration_s)?,
        Action::Stall => {
            sensor_of(&target)?;
            signal::stall(&target, duration_s)?
        }
        Action::Flood => {
            let nominal = sensor_of(&target)?;
            let rate = args.rate.unwrap_or(DEFAULT_FLOOD_FACTOR * nominal);
            inject::run(&target, inject::Kind::Flood, rate, duration_s)?
        }
        Action::Corrupt => {
            let nominal = sensor_of(&target)?;
            let rate = args.rate.unwrap_or(nominal);
            inject::run(&target, inject::Kind::Corrupt, rate, duration_s)?
        }
    };
    report["action"] = args.action.name().into();
    report["target"] = args.target.clone().into();
    report["pid"] = pid.into();
    Ok(report)
}

/// The nominal rate of the target, which must be a sensor driver.
fn sensor_of(target: &Target) -> anyhow::Result<f64> {
    match target.config.process(target.name).map(|p| &p.role) {
        Some(Role::Sensor(s)) => Ok(s.rate_hz),
        Some(other) => anyhow::bail!(
            "`{}` is a {} process; this action works on sensor drivers only",
            target.name,
            other.kind_name()
        ),
        None => anyhow::bail!("`{}` is not in the configuration", target.name),
    }
}

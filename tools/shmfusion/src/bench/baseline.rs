//! The raw iceoryx2 baseline: `shmfusion-pingpong` in both wait modes.

use std::time::Duration;

use hdrhistogram::Histogram;
use shmfusion_runtime::bench::read_dir;
use shmfusion_runtime::WaitMode;

use super::{helpers, Env};

/// Ping-pong runs per baseline (one per wait mode).
pub const PHASES: usize = 2;

/// One baseline: the one-way hops of each wait mode.
pub struct Baseline {
    pub event: Histogram<u64>,
    pub spin: Histogram<u64>,
    /// Pings that got no answer (should be none).
    pub lost: u64,
}

impl Baseline {
    pub fn of(&self, mode: WaitMode) -> &Histogram<u64> {
        match mode {
            WaitMode::Event => &self.event,
            WaitMode::Spin => &self.spin,
        }
    }
}

/// Runs the ping-pong in both modes; `when` (`before`, `after`) names the phase.
pub fn run_all(env: &Env, when: &str, secs: f64) -> anyhow::Result<Baseline> {
    let mut lost = 0;
    let mut one = |mode: WaitMode| -> anyhow::Result<Histogram<u64>> {
        env.progress
            .set_message(format!("raw iceoryx2 ping-pong, {mode}, {when}"));
        let (h, l) = pingpong(env, mode, &format!("baseline-{mode}-{when}"), secs)?;
        lost += l;
        env.progress.inc(1);
        Ok(h)
    };
    let event = one(WaitMode::Event)?;
    let spin = one(WaitMode::Spin)?;
    Ok(Baseline { event, spin, lost })
}

fn pingpong(
    env: &Env,
    mode: WaitMode,
    phase: &str,
    secs: f64,
) -> anyhow::Result<(Histogram<u64>, u64)> {
    let dir = env.phase_dir(phase)?;
    let common = |role: &str, name: &str| {
        vec![
            "--role".to_string(),
            role.to_string(),
            "--prefix".to_string(),
            env.setup.prefix.clone(),
            "--mode".to_string(),
            mode.to_string(),
            "--name".to_string(),
            name.to_string(),
            "--rate".to_string(),
            env.imu_rate_hz.to_string(),
            "--duration".to_string(),
            secs.to_string(),
            "--bench-out".to_string(),
            dir.display().to_string(),
        ]
    };
    let program = "shmfusion-pingpong";
    let mut pong = vec![helpers::start(
        env,
        &format!("{phase}-pong"),
        program,
        common("pong", "pong"),
    )?];
    let mut ping = helpers::start(
        env,
        &format!("{phase}-ping"),
        program,
        common("ping", "ping"),
    )?;
    // The spinning baseline stays an ordinary process: spinning under SCHED_FIFO would starve
    // the machine.
    let realtime = match mode {
        WaitMode::Event => helpers::make_realtime(env, "pong", pong[0].pid())
            .and_then(|()| helpers::make_realtime(env, "ping", ping.pid())),
        WaitMode::Spin => Ok(()),
    };
    if let Err(e) = realtime {
        helpers::stop(&mut pong);
        helpers::stop(std::slice::from_mut(&mut ping));
        return Err(e);
    }
    let done = helpers::wait_done(&mut ping, Duration::from_secs_f64(secs + 20.0));
    helpers::stop(&mut pong);
    done?;
    let recorded = read_dir(&dir)?;
    let ping = recorded
        .get("ping")
        .ok_or_else(|| anyhow::anyhow!("{}: the ping side wrote no figures", dir.display()))?;
    let hops = ping
        .series
        .iter()
        .find(|s| s.name() == "hop")
        .ok_or_else(|| anyhow::anyhow!("{}: no hop series", dir.display()))?;
    let lost = ping
        .values
        .get("lost")
        .and_then(|v| v.as_u64())
        .unwrap_or(0);
    Ok((hops.histogram.clone(), lost))
}

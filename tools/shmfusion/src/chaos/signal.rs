//! The actions done with signals: kill, stop, stall.

use std::time::{Duration, Instant};

use shmfusion_drivers::stall::{RESUME_SIGNAL, STALL_SIGNAL};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::Shutdown;

use super::Target;

fn send(target: &Target, signal: libc::c_int) -> anyhow::Result<u64> {
    let at_ns = monotonic_ns();
    // SAFETY: kill on a pid checked to be a child of the pipeline's `up`.
    if unsafe { libc::kill(target.pid as libc::pid_t, signal) } != 0 {
        anyhow::bail!(
            "cannot signal `{}` (pid {}): {}",
            target.name,
            target.pid,
            std::io::Error::last_os_error()
        );
    }
    Ok(at_ns)
}

/// SIGKILL: the process dies without cleaning up, as in a crash.
pub fn kill(target: &Target) -> anyhow::Result<serde_json::Value> {
    let at_ns = send(target, libc::SIGKILL)?;
    Ok(serde_json::json!({ "at_ns": at_ns }))
}

/// Sends `begin`, waits `duration_s` (or until Ctrl-C), then always sends `end`, so that an
/// interrupted chaos run never leaves the target frozen.
fn for_a_while(
    target: &Target,
    begin: libc::c_int,
    end: libc::c_int,
    duration_s: f64,
) -> anyhow::Result<serde_json::Value> {
    let shutdown = Shutdown::install()?;
    let at_ns = send(target, begin)?;
    let until = Instant::now() + Duration::from_secs_f64(duration_s);
    while Instant::now() < until && !shutdown.requested() {
        std::thread::sleep(Duration::from_millis(5).min(until - Instant::now()));
    }
    let end_ns = send(target, end)?;
    Ok(serde_json::json!({ "at_ns": at_ns, "end_ns": end_ns }))
}

/// SIGSTOP, SIGCONT after `duration_s`.
pub fn stop(target: &Target, duration_s: f64) -> anyhow::Result<serde_json::Value> {
    for_a_while(target, libc::SIGSTOP, libc::SIGCONT, duration_s)
}

/// A sensor driver stops publishing for `duration_s` but stays alive.
pub fn stall(target: &Target, duration_s: f64) -> anyhow::Result<serde_json::Value> {
    for_a_while(target, STALL_SIGNAL, RESUME_SIGNAL, duration_s)
}

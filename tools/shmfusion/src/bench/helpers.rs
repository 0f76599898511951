//! The benchmark's own helper processes (ping-pong, scale publishers and readers), started and
//! stopped with the same machinery as the pipeline's children.

use std::time::Duration;

use crate::up::child::Supervised;
use crate::up::plan::ChildSpec;

use super::Env;

/// Starts `program` (built beside `shmfusion`) as `name`, its output in the work directory.
pub fn start(
    env: &Env,
    name: &str,
    program: &str,
    args: Vec<String>,
) -> anyhow::Result<Supervised> {
    let program_path = env.setup.program(program);
    if !program_path.is_file() {
        anyhow::bail!(
            "cannot find {} (build the workspace first: cargo build)",
            program_path.display()
        );
    }
    Supervised::start(ChildSpec {
        name: name.to_string(),
        kind: "bench",
        program: program_path,
        args,
        stop_rank: 0,
        stdout: Some(env.work_dir.join(format!("{name}.out"))),
        relay: None,
    })
}

/// SCHED_FIFO priority of the latency path under `--realtime`: above every ordinary process,
/// well below the kernel's own real-time threads.
pub const REALTIME_PRIORITY: i32 = 10;

/// Under `--realtime`, gives process `pid` (`name`, for the message) the SCHED_FIFO priority
/// [`REALTIME_PRIORITY`]; does nothing otherwise.
pub fn make_realtime(env: &Env, name: &str, pid: Option<u32>) -> anyhow::Result<()> {
    let (true, Some(pid)) = (env.realtime, pid) else {
        return Ok(());
    };
    let param = libc::sched_param {
        sched_priority: REALTIME_PRIORITY,
    };
    // SAFETY: plain syscall on a child of ours, with a valid sched_param.
    let rc = unsafe { libc::sched_setscheduler(pid as libc::pid_t, libc::SCHED_FIFO, &param) };
    if rc != 0 {
        anyhow::bail!(
            "--realtime: cannot give {name} (pid {pid}) SCHED_FIFO priority {REALTIME_PRIORITY}: {}",
            std::io::Error::last_os_error()
        );
    }
    Ok(())
}

/// Stops `children` (SIGTERM, then SIGKILL after a timeout) and says whether all exited cleanly.
pub fn stop(children: &mut [Supervised]) -> bool {
    for child in children.iter_mut() {
        child.terminate();
    }
    let mut clean = true;
    for child in children.iter_mut() {
        if let Err(e) = child.wait_stopped(Duration::from_secs(5)) {
            tracing::error!(process = %child.spec.name, "cannot stop: {e}");
        }
        clean &= child.last_status.is_some_and(|s| s.success());
    }
    clean
}

/// Waits up to `timeout` for `child` to print `ready` (its standard output is its file).
pub fn wait_ready(env: &Env, child: &mut Supervised, timeout: Duration) -> anyhow::Result<()> {
    let path = child.spec.stdout.clone().unwrap_or_default();
    let deadline = std::time::Instant::now() + timeout;
    loop {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        if text.lines().any(|l| l == "ready") {
            return Ok(());
        }
        child.supervise_once_for_start()?;
        if env.shutdown.requested() {
            anyhow::bail!("interrupted");
        }
        if std::time::Instant::now() >= deadline {
            anyhow::bail!("`{}` was not ready within {timeout:?}", child.spec.name);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits up to `timeout` for `child` to finish by itself; an error if it did not, or failed.
pub fn wait_done(child: &mut Supervised, timeout: Duration) -> anyhow::Result<()> {
    child.wait_stopped(timeout)?;
    match child.last_status {
        Some(s) if s.success() => Ok(()),
        Some(s) => anyhow::bail!(
            "`{}` failed ({}); see {}",
            child.spec.name,
            crate::up::describe(s),
            child
                .spec
                .stdout
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string())
        ),
        None => anyhow::bail!("`{}` did not finish", child.spec.name),
    }
}

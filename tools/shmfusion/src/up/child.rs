//! One supervised child process.

use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::plan::ChildSpec;

/// First restart delay; it doubles with every crash in a row, up to [`MAX_BACKOFF`].
const FIRST_BACKOFF: Duration = Duration::from_millis(200);
const MAX_BACKOFF: Duration = Duration::from_secs(5);
/// A child that ran this long before crashing starts over at the first delay.
const STABLE_AFTER: Duration = Duration::from_secs(10);

pub struct Supervised {
    pub spec: ChildSpec,
    child: Option<Child>,
    started_at: Instant,
    restart_at: Option<Instant>,
    backoff: Duration,
    pub restarts: u32,
    pub last_status: Option<ExitStatus>,
    pid: Option<u32>,
}

impl Supervised {
    pub fn start(spec: ChildSpec) -> anyhow::Result<Self> {
        let mut s = Self {
            spec,
            child: None,
            started_at: Instant::now(),
            restart_at: None,
            backoff: FIRST_BACKOFF,
            restarts: 0,
            last_status: None,
            pid: None,
        };
        s.spawn()?;
        Ok(s)
    }

    /// Process id of the current (or last) run.
    pub fn pid(&self) -> Option<u32> {
        self.pid
    }

    fn spawn(&mut self) -> anyhow::Result<()> {
        let mut command = Command::new(&self.spec.program);
        command.args(&self.spec.args).stdin(Stdio::null());
        if let Some(path) = &self.spec.stdout {
            let file = File::options()
                .create(true)
                .append(true)
                .open(path)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            command.stdout(file);
        }
        // Its own process group, so a Ctrl-C in the terminal reaches only `up`, which then stops
        // the children in order; and SIGTERM if `up` itself dies, so no child is orphaned.
        command.process_group(0);
        // SAFETY: prctl is async-signal-safe and touches only the child being started.
        unsafe {
            command.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = command
            .spawn()
            .map_err(|e| anyhow::anyhow!("cannot start {}: {e}", self.spec.program.display()))?;
        tracing::info!(process = %self.spec.name, pid = child.id(), "started");
        self.pid = Some(child.id());
        self.child = Some(child);
        self.started_at = Instant::now();
        Ok(())
    }

    /// Process id of the current run, `None` while it waits for a restart.
    pub fn running_pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Looks after the child: notices an exit and restarts it when its backoff has passed.
    /// Returns whether anything changed (an exit or a restart).
    pub fn supervise(&mut self) -> anyhow::Result<bool> {
        let mut changed = false;
        if let Some(child) = &mut self.child {
            if let Some(status) = child.try_wait()? {
                self.child = None;
                self.last_status = Some(status);
                if self.started_at.elapsed() >= STABLE_AFTER {
                    self.backoff = FIRST_BACKOFF;
                }
                tracing::warn!(
                    process = %self.spec.name,
                    status = %describe(status),
                    restart_in_ms = self.backoff.as_millis() as u64,
                    "exited; restarting"
                );
                self.restart_at = Some(Instant::now() + self.backoff);
                self.backoff = (self.backoff * 2).min(MAX_BACKOFF);
                changed = true;
            }
        }
        if self.restart_at.is_some_and(|at| Instant::now() >= at) {
            self.restart_at = None;
            self.restarts += 1;
            tracing::warn!(process = %self.spec.name, restart = self.restarts, "restarting");
            self.spawn()?;
            changed = true;
        }
        Ok(changed)
    }

    /// Asks the child to stop (SIGTERM).
    pub fn terminate(&mut self) {
        self.restart_at = None;
        if let Some(child) = &self.child {
            // SAFETY: kill on the pid of a child we own and have not reaped yet.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
        }
    }

    /// Waits up to `timeout` for the child to exit after [`Self::terminate`], then kills it.
    pub fn wait_stopped(&mut self, timeout: Duration) -> anyhow::Result<()> {
        let Some(child) = &mut self.child else {
            return Ok(());
        };
        let deadline = Instant::now() + timeout;
        let status = loop {
            if let Some(status) = child.try_wait()? {
                break status;
            }
            if Instant::now() >= deadline {
                tracing::error!(process = %self.spec.name, "did not stop in time; killing it");
                child.kill()?;
                break child.wait()?;
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        tracing::debug!(process = %self.spec.name, status = %describe(status), "stopped");
        self.last_status = Some(status);
        self.child = None;
        Ok(())
    }
}

/// "exit 0", "exit 3", "signal 9".
pub fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit {code}"),
        (None, Some(signal)) => format!("signal {signal}"),
        _ => "unknown".to_string(),
    }
}

impl Supervised {
    /// During start-up a child that exits is an error, not something to restart.
    pub fn supervise_once_for_start(&mut self) -> anyhow::Result<()> {
        if let Some(child) = &mut self.child {
            if let Some(status) = child.try_wait()? {
                self.last_status = Some(status);
                self.child = None;
                anyhow::bail!(
                    "`{}` exited during start-up ({})",
                    self.spec.name,
                    describe(status)
                );
            }
        }
        Ok(())
    }
}

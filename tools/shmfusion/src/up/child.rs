//! One supervised child process.

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufRead, Write};
use std::os::fd::AsRawFd;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use shmfusion_process::readiness::{self, Pipe};
use shmfusion_runtime::clock::monotonic_ns;

use super::plan::ChildSpec;
use super::stderr_tail::{keep_line, StderrTail};

/// How long a child may take from its start to reporting ready ([`readiness`]), by default.
pub const READY_TIMEOUT: Duration = Duration::from_secs(10);

/// How often a child may crash before `up` gives up on it (systemd's `StartLimitBurst` within
/// `StartLimitIntervalSec`): a child that cannot run is an error to report, not a loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestartLimit {
    /// Crashes allowed within `window`; one more stops the pipeline.
    pub burst: u32,
    pub window: Duration,
}

impl Default for RestartLimit {
    fn default() -> Self {
        Self {
            burst: 5,
            window: Duration::from_secs(30),
        }
    }
}

/// How `up` looks after its children.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervision {
    pub restart: RestartLimit,
    /// How long a child may take from its start to reporting ready; one that takes longer is
    /// an error at start-up, and later killed and restarted like a crash.
    pub ready_timeout: Duration,
}

impl Default for Supervision {
    fn default() -> Self {
        Self {
            restart: RestartLimit::default(),
            ready_timeout: READY_TIMEOUT,
        }
    }
}

/// First restart delay; it doubles with every crash in a row, up to [`MAX_BACKOFF`].
const FIRST_BACKOFF: Duration = Duration::from_millis(200);
const MAX_BACKOFF: Duration = Duration::from_secs(5);
/// A child that ran this long before crashing starts over at the first delay.
const STABLE_AFTER: Duration = Duration::from_secs(10);

/// One run of a child: when it started, when it reported ready, how it ended
/// (`CLOCK_MONOTONIC` ns), for the run summary.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunRecord {
    pub pid: u32,
    pub started_ns: u64,
    pub ready_ns: Option<u64>,
    pub ended_ns: Option<u64>,
    /// "exit 0", "signal 9" ([`describe`]).
    pub exit: Option<String>,
}

/// Where a child's current run stands on readiness.
#[derive(Debug)]
enum Readiness {
    /// Started; its report has not come yet.
    Waiting(readiness::Watch),
    Ready,
}

pub struct Supervised {
    pub spec: ChildSpec,
    child: Option<Child>,
    /// The newest lines of its standard error, over all its runs.
    stderr_tail: StderrTail,
    /// When it crashed, within the restart limit's window.
    crashes: VecDeque<Instant>,
    readiness: Option<Readiness>,
    /// Every run so far, the current one last.
    pub runs: Vec<RunRecord>,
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
            stderr_tail: Arc::new(Mutex::new(VecDeque::new())),
            crashes: VecDeque::new(),
            readiness: None,
            runs: Vec::new(),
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
        // Standard error is always read (its last lines are quoted when the child fails): by
        // the relay when there is one, else forwarded with the child's name.
        command
            .args(&self.spec.args)
            .stdin(Stdio::null())
            .stderr(Stdio::piped());
        if self.spec.relay.is_some() {
            // JSON lines, which the relay reads level, file and line from.
            command.env(shmfusion_process::context::LOG_FORMAT_ENV, "json");
            if self.spec.stdout.is_none() {
                command.stdout(Stdio::piped());
            }
        }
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
        let pipe = Pipe::new().map_err(|e| anyhow::anyhow!("cannot create a pipe: {e}"))?;
        let ready_fd = pipe.child_end.as_raw_fd();
        command.env(readiness::READY_FD_ENV, ready_fd.to_string());
        // SAFETY: prctl and fcntl are async-signal-safe and touch only the child being started.
        unsafe {
            command.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Pipe::inherit_in_child(ready_fd)
            });
        }
        let mut child = command
            .spawn()
            .map_err(|e| anyhow::anyhow!("cannot start {}: {e}", self.spec.program.display()))?;
        let tail = Arc::clone(&self.stderr_tail);
        match (&self.spec.relay, child.stderr.take()) {
            (Some(relay), Some(stderr)) => relay.stderr(&self.spec.name, stderr, tail),
            (None, Some(stderr)) => forward_stderr(&self.spec.name, stderr, tail),
            (_, None) => {}
        }
        if let (Some(relay), Some(stdout)) = (&self.spec.relay, child.stdout.take()) {
            relay.tables(stdout);
        }
        // Only the child holds the write end now: its exit closes the pipe.
        drop(pipe.child_end);
        tracing::debug!(process = %self.spec.name, pid = child.id(), "started");
        self.runs.push(RunRecord {
            pid: child.id(),
            started_ns: monotonic_ns(),
            ..Default::default()
        });
        self.pid = Some(child.id());
        self.child = Some(child);
        self.readiness = Some(Readiness::Waiting(pipe.watch));
        self.started_at = Instant::now();
        Ok(())
    }

    /// Whether the current run has reported ready. Notes the time of the report, once.
    pub fn poll_ready(&mut self) -> bool {
        match &mut self.readiness {
            Some(Readiness::Ready) => true,
            Some(Readiness::Waiting(watch)) => {
                if watch.poll() != readiness::State::Ready {
                    return false;
                }
                self.readiness = Some(Readiness::Ready);
                if let Some(run) = self.runs.last_mut() {
                    run.ready_ns = Some(monotonic_ns());
                }
                let after_ms = self.started_at.elapsed().as_secs_f64() * 1e3;
                tracing::info!(
                    process = %self.spec.name,
                    pid = self.pid,
                    after = %format!("{after_ms:.0} ms"),
                    "ready"
                );
                true
            }
            None => false,
        }
    }

    /// Records the end of the current run.
    fn ended(&mut self, status: ExitStatus) {
        self.child = None;
        self.readiness = None;
        self.last_status = Some(status);
        if let Some(run) = self.runs.last_mut() {
            run.ended_ns = Some(monotonic_ns());
            run.exit = Some(describe(status));
        }
    }

    /// Process id of the current run, `None` while it waits for a restart.
    pub fn running_pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Looks after the child: notices an exit and restarts it when its backoff has passed.
    /// Returns whether anything changed (an exit or a restart); an error when it crashed more
    /// often than `limit` allows, naming it and quoting its last lines.
    pub fn supervise(&mut self, supervision: &Supervision) -> anyhow::Result<bool> {
        let limit = &supervision.restart;
        let timeout = supervision.ready_timeout;
        let mut changed = false;
        if self.child.is_some() && !self.poll_ready() && self.started_at.elapsed() > timeout {
            // Hung before its loop (a restart that cannot subscribe, say): a crash like any
            // other, restarted with the same backoff.
            tracing::error!(
                process = %self.spec.name,
                "did not report ready within {timeout:?} of its start; killing it"
            );
            if let Some(child) = &mut self.child {
                let _ = child.kill();
            }
        }
        if let Some(child) = &mut self.child {
            if let Some(status) = child.try_wait()? {
                self.ended(status);
                let now = Instant::now();
                self.crashes.push_back(now);
                while self
                    .crashes
                    .front()
                    .is_some_and(|&t| now.duration_since(t) > limit.window)
                {
                    self.crashes.pop_front();
                }
                if self.crashes.len() > limit.burst as usize {
                    anyhow::bail!(
                        "`{}` exited {} times within {:?} (last: {}); giving up on it. Its last \
                         lines:\n{}",
                        self.spec.name,
                        self.crashes.len(),
                        limit.window,
                        describe(status),
                        self.last_lines()
                    );
                }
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

    /// The newest lines of its standard error, one per line, prefixed with its name.
    pub fn last_lines(&self) -> String {
        let tail = self.stderr_tail.lock().unwrap_or_else(|p| p.into_inner());
        if tail.is_empty() {
            return "  (nothing on its standard error)".to_string();
        }
        tail.iter()
            .map(|l| format!("  [{}] {l}", self.spec.name))
            .collect::<Vec<_>>()
            .join("\n")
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
        self.ended(status);
        Ok(())
    }
}

/// Copies the child's standard error to this process's, each line marked with the child's name
/// (`[imu] …`, as `ros2 launch` does; in JSON log mode a `"process"` field is added to each line
/// instead, so the lines stay JSON), and keeps the newest lines in `tail`.
fn forward_stderr(name: &str, stderr: std::process::ChildStderr, tail: StderrTail) {
    let json = std::env::var("SHMFUSION_LOG_FORMAT").is_ok_and(|v| v == "json");
    let thread_name = format!("stderr-{name}");
    let name = name.to_string();
    let spawned = std::thread::Builder::new()
        .name(thread_name)
        .spawn(move || {
            for line in std::io::BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                let marked = match serde_json::from_str::<serde_json::Value>(&line) {
                    Ok(serde_json::Value::Object(mut fields)) if json => {
                        fields.insert("process".into(), name.clone().into());
                        serde_json::Value::Object(fields).to_string()
                    }
                    _ => format!("[{name}] {line}"),
                };
                // One write per line: lines of different children never interleave.
                let _ = writeln!(std::io::stderr().lock(), "{marked}");
                keep_line(&tail, line);
            }
        });
    if let Err(e) = spawned {
        tracing::warn!("cannot forward a child's standard error: {e}");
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
                self.ended(status);
                // Its last lines say why; the forwarding thread may still be reading them.
                std::thread::sleep(Duration::from_millis(50));
                anyhow::bail!(
                    "`{}` exited during start-up ({}). Its last lines:\n{}",
                    self.spec.name,
                    describe(status),
                    self.last_lines()
                );
            }
        }
        Ok(())
    }
}

//! `shmfusion up`: starts every process of a configuration as a child, waits until each has
//! joined the bus, supervises them (a crashed child is restarted with backoff), and stops them
//! in order on Ctrl-C, SIGTERM or the end of `--duration`: drivers first, logger last, so the log
//! holds everything that was published. Prints the MCAP path and writes a run summary beside it.

pub mod child;
pub mod console;
pub mod lock;
mod nodes;
pub mod plan;
pub mod relay;
pub mod state;
mod stderr_tail;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use shmfusion_config::{Config, Role};
use shmfusion_process::context::EXIT_CONFIG;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::Shutdown;

use crate::UpArgs;
pub use child::{describe, RestartLimit, Supervised, Supervision};

/// How long a child may take to stop after SIGTERM before it is killed.
const STOP_TIMEOUT: Duration = Duration::from_secs(5);
const SUPERVISE_PERIOD: Duration = Duration::from_millis(20);

pub fn run(args: UpArgs) -> ExitCode {
    exit_code(up(args))
}

/// The exit status of a command that ended with `result`, its error logged.
pub fn exit_code(result: Result<ExitCode, Failure>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(Failure::Usage(e)) => {
            crate::usage_error(&format!("{e:#}"));
            ExitCode::from(EXIT_CONFIG)
        }
        Err(Failure::Run(e)) => {
            tracing::error!("{e:#}");
            ExitCode::FAILURE
        }
    }
}

pub enum Failure {
    /// Bad configuration or command line: nothing was started.
    Usage(anyhow::Error),
    Run(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Run(e)
    }
}

/// Checks `--duration`: absent, or a positive number of seconds.
pub fn check_duration(duration: Option<f64>) -> Result<(), Failure> {
    match duration {
        Some(d) if !shmfusion_config::limits::is_duration(d) => {
            Err(Failure::Usage(anyhow::anyhow!(
                "--duration {}: {}",
                shmfusion_config::limits::show(d),
                shmfusion_config::limits::duration_rule()
            )))
        }
        _ => Ok(()),
    }
}

/// Everything a run of a pipeline is started from, checked: nothing has been started yet.
pub struct Setup {
    pub config: Config,
    pub config_path: Option<PathBuf>,
    pub prefix: String,
    pub log_dir: PathBuf,
    pub iox_config: iceoryx2::config::Config,
    /// File-name stem of this run's log, summary and child outputs.
    pub stem: String,
    pub mcap_path: PathBuf,
    /// Whether every child's standard output goes to a file (see [`plan::Run::capture_stdout`]).
    pub capture_stdout: bool,
    /// How the children are looked after.
    pub supervision: Supervision,
    /// The live view's address from `--foxglove ADDR`.
    pub listen: Option<SocketAddr>,
    /// Where the children's output goes (`None`: inherited).
    pub relay: Option<relay::Relay>,
    bin_dir: PathBuf,
    /// Held while this run lives: no other `up` of the prefix can start.
    _lock: lock::PrefixLock,
}

/// `up --foxglove`: where the live view listens, or `off`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LiveView {
    Off,
    At(SocketAddr),
}

/// Parses `--foxglove`: `off` or an IP address with its port.
pub fn parse_live_view(text: &str) -> Result<LiveView, String> {
    if text == "off" {
        return Ok(LiveView::Off);
    }
    text.parse().map(LiveView::At).map_err(|_| {
        "expected `off` or an IP address and port, such as 127.0.0.1:8765 (this machine only) \
         or 0.0.0.0:8765 (every network)"
            .to_string()
    })
}

impl Setup {
    /// Loads the configuration and checks the prefix (free, valid) and the log directory.
    pub fn new(
        config_path: Option<PathBuf>,
        prefix: Option<String>,
        log_dir: Option<PathBuf>,
    ) -> Result<Self, Failure> {
        let config = Config::load(config_path.as_deref()).map_err(|e| Failure::Usage(e.into()))?;
        let prefix = prefix.unwrap_or_else(|| config.prefix.clone());
        let valid_prefix = !prefix.is_empty()
            && prefix.len() <= 32
            && prefix
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !valid_prefix {
            return Err(Failure::Usage(anyhow::anyhow!(
                "--prefix {prefix}: use 1 to 32 letters, digits, '_' or '-'"
            )));
        }
        let log_dir = log_dir.unwrap_or_else(|| config.log_dir.clone());
        std::fs::create_dir_all(&log_dir).map_err(|e| {
            anyhow::anyhow!(
                "{}: cannot create the log directory: {e}",
                log_dir.display()
            )
        })?;
        let lock = lock::PrefixLock::acquire(&prefix).map_err(Failure::Usage)?;
        let iox_config = shmfusion_runtime::bus::iceoryx_config(&prefix)
            .map_err(|e| Failure::Usage(e.into()))?;
        let running = nodes::alive(&iox_config)?;
        if !running.is_empty() {
            return Err(Failure::Usage(anyhow::anyhow!(
                "prefix `{prefix}` is in use by a running pipeline (nodes {}); stop it or choose another --prefix",
                running.join(", ")
            )));
        }
        // What an earlier run's killed processes left (a service that hangs in creation would
        // stop this one from starting).
        nodes::remove_dead(&iox_config);
        let unix_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let stem = format!("{prefix}-{unix_s}-{}", std::process::id());
        let mcap_path = log_dir.join(format!("{stem}.mcap"));
        Ok(Self {
            config,
            config_path,
            prefix,
            log_dir,
            iox_config,
            stem,
            mcap_path,
            capture_stdout: false,
            supervision: Supervision::default(),
            listen: None,
            relay: None,
            bin_dir: bin_dir()?,
            _lock: lock,
        })
    }

    /// Applies `--foxglove`: `off` leaves the live view out, an address moves it there.
    pub fn live_view(&mut self, choice: Option<LiveView>) {
        let has = |c: &Config| {
            c.processes
                .iter()
                .any(|p| matches!(p.role, Role::Foxglove(_)))
        };
        match choice {
            None => {}
            Some(LiveView::Off) => self
                .config
                .processes
                .retain(|p| !matches!(p.role, Role::Foxglove(_))),
            Some(LiveView::At(address)) => {
                if !has(&self.config) {
                    tracing::warn!(
                        "--foxglove {address}: {} has no live view (a [[process]] of kind \
                         \"foxglove\"), so there is none to move",
                        self.config.origin
                    );
                }
                self.listen = Some(address);
            }
        }
    }

    /// Path of the program `name` built beside this one.
    pub fn program(&self, name: &str) -> PathBuf {
        self.bin_dir.join(name)
    }
}

/// The directory of this program, where the other programs of the workspace are built.
fn bin_dir() -> anyhow::Result<PathBuf> {
    Ok(std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("cannot find this program's directory: {e}"))?
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default())
}

/// A started pipeline: its children, supervised until [`Pipeline::stop`].
pub struct Pipeline {
    pub children: Vec<Supervised>,
    /// How long children may take to get ready, and when `up` gives up on one that keeps
    /// crashing.
    pub supervision: Supervision,
    iox_config: iceoryx2::config::Config,
    /// The state file `shmfusion chaos` finds the children by.
    record: StateRecord,
}

impl Pipeline {
    /// Starts every process of `setup`, each after the previous joined the bus, passing
    /// `extra_args` to all. On an error the children started so far are in the pipeline
    /// still, so that [`Pipeline::stop`] stops them.
    pub fn start(
        setup: &Setup,
        shutdown: &Shutdown,
        extra_args: &[String],
    ) -> (Self, Result<(), Failure>) {
        let epoch_ns = monotonic_ns();
        let mut pipeline = Self {
            children: Vec::new(),
            supervision: setup.supervision,
            iox_config: setup.iox_config.clone(),
            record: StateRecord {
                state: state::UpState {
                    prefix: setup.prefix.clone(),
                    up_pid: std::process::id(),
                    config: setup.config_path.clone(),
                    log_dir: setup.log_dir.clone(),
                    mcap: setup.mcap_path.clone(),
                    epoch_ns,
                    children: Vec::new(),
                },
            },
        };
        let specs = plan::children(&plan::Run {
            config: &setup.config,
            config_path: setup.config_path.as_deref(),
            prefix: &setup.prefix,
            log_dir: &setup.log_dir,
            mcap_path: &setup.mcap_path,
            stem: &setup.stem,
            epoch_ns,
            bin_dir: &setup.bin_dir,
            extra_args,
            capture_stdout: setup.capture_stdout,
            listen: setup.listen,
            relay: setup.relay.clone(),
        });
        let result = match specs {
            Ok(specs) => start_all(
                specs,
                setup.supervision.ready_timeout,
                shutdown,
                &mut pipeline.children,
                &mut pipeline.record,
            )
            .map_err(Failure::Run),
            Err(e) => Err(Failure::Usage(e)),
        };
        (pipeline, result)
    }

    /// Supervises until shutdown or the end of `duration`.
    pub fn supervise(&mut self, shutdown: &Shutdown, duration: Option<f64>) -> anyhow::Result<()> {
        supervise(
            &mut self.children,
            &self.supervision,
            &self.iox_config,
            shutdown,
            duration,
            &mut self.record,
        )
    }

    /// Stops every child in order and removes what killed ones left in shared memory.
    pub fn stop(&mut self) {
        state::UpState::remove(&self.record.state.prefix);
        stop_all(&mut self.children);
        nodes::remove_dead(&self.iox_config);
        shmfusion_runtime::bus::remove_unused_domain_segment(&self.iox_config);
    }

    /// Whether every child's last run ended with status 0.
    pub fn all_clean(&self) -> bool {
        self.children
            .iter()
            .all(|c| c.last_status.is_some_and(|s| s.success()))
    }
}

fn up(args: UpArgs) -> Result<ExitCode, Failure> {
    relay::name_own_lines("up");
    check_duration(args.duration)?;
    let mut setup = Setup::new(
        args.config.clone(),
        args.prefix.clone(),
        args.log_dir.clone(),
    )?;
    setup.supervision = Supervision {
        restart: RestartLimit {
            burst: args.restart_limit,
            window: Duration::from_secs_f64(args.restart_window),
        },
        ready_timeout: Duration::from_secs_f64(args.ready_timeout),
    };
    setup.live_view(args.foxglove);
    let shutdown =
        Shutdown::install().map_err(|e| anyhow::anyhow!("cannot install signal handlers: {e}"))?;
    // Every child's log lines, and up's own, go to the console and onto the log channel.
    let log_bus = relay::LogBus::start(&setup.prefix)?;
    setup.relay = Some(relay::Relay::new(
        console::global().clone(),
        log_bus.sender(),
    ));
    let (mut pipeline, started) = Pipeline::start(&setup, &shutdown, &[]);
    let outcome = match started {
        Ok(()) => pipeline
            .supervise(&shutdown, args.duration)
            .map_err(Failure::Run),
        Err(e) => Err(e),
    };
    pipeline.stop();
    // The last table stays where it is; what follows prints below it.
    console::global().release();
    log_bus.stop();
    // Once more after the last node (up's own) left: a child killed during the stop may have
    // been listed as alive a moment ago.
    nodes::remove_dead(&setup.iox_config);
    shmfusion_runtime::bus::remove_unused_domain_segment(&setup.iox_config);

    let summary = summary(
        &pipeline.children,
        &setup.mcap_path,
        &setup.stem,
        &setup.log_dir,
    );
    let summary_path = setup.log_dir.join(format!("{}.summary.json", setup.stem));
    if let Err(e) = std::fs::write(&summary_path, format!("{summary:#}\n")) {
        tracing::error!(
            "{}: cannot write the run summary: {e}",
            summary_path.display()
        );
    }
    outcome?;
    for path in log_files(&setup.mcap_path) {
        println!("{}", path.display());
    }
    Ok(if pipeline.all_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Starts the children one by one in [`plan`]'s order, each after the previous reported ready
/// (subscribed and inside its loop, [`shmfusion_process::readiness`]): every reader waits
/// before its publishers start.
fn start_all(
    specs: Vec<plan::ChildSpec>,
    ready_timeout: Duration,
    shutdown: &Shutdown,
    children: &mut Vec<Supervised>,
    record: &mut StateRecord,
) -> anyhow::Result<()> {
    for spec in specs {
        let name = spec.name.clone();
        children.push(Supervised::start(spec)?);
        record.update(children);
        let child = children.last_mut().expect("just pushed");
        let deadline = Instant::now() + ready_timeout;
        while !child.poll_ready() {
            if shutdown.requested() {
                return Ok(());
            }
            child.supervise_once_for_start()?;
            if Instant::now() >= deadline {
                anyhow::bail!(
                    "`{name}` did not report ready within {ready_timeout:?} of its start (it \
                     never subscribed and entered its loop). Its last lines:\n{}",
                    child.last_lines()
                );
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    tracing::info!(processes = children.len(), "pipeline up");
    Ok(())
}

/// Supervises until shutdown or the end of `duration`.
fn supervise(
    children: &mut [Supervised],
    supervision: &Supervision,
    iox_config: &iceoryx2::config::Config,
    shutdown: &Shutdown,
    duration: Option<f64>,
    record: &mut StateRecord,
) -> anyhow::Result<()> {
    let end = duration.map(|d| Instant::now() + Duration::from_secs_f64(d));
    while !shutdown.requested() && end.is_none_or(|end| Instant::now() < end) {
        let mut changed = false;
        for child in children.iter_mut() {
            changed |= child.supervise(supervision)?;
        }
        if changed {
            record.update(children);
            // A child that exited may have been killed half-way through making its node or a
            // service: what it left would fail its restart.
            nodes::remove_dead(iox_config);
        }
        std::thread::sleep(SUPERVISE_PERIOD);
    }
    Ok(())
}

/// Stops the children in reverse start order, rank by rank.
fn stop_all(children: &mut [Supervised]) {
    let mut ranks: Vec<u8> = children.iter().map(|c| c.spec.stop_rank).collect();
    ranks.sort_unstable();
    ranks.dedup();
    for rank in ranks.into_iter().rev() {
        for child in children.iter_mut().filter(|c| c.spec.stop_rank == rank) {
            child.terminate();
        }
        for child in children.iter_mut().filter(|c| c.spec.stop_rank == rank) {
            if let Err(e) = child.wait_stopped(STOP_TIMEOUT) {
                tracing::error!(process = %child.spec.name, "cannot stop: {e}");
            }
        }
    }
}

/// The MCAP files of a run logged to `mcap_path`: that file and, when the logger was restarted,
/// the `{stem}.{n}.mcap` files its successors wrote beside it (it never overwrites one), in the
/// order they were written.
fn log_files(mcap_path: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::iter::once(mcap_path.to_path_buf())
        .chain((1..1000).map(|n| mcap_path.with_extension(format!("{n}.mcap"))))
        .take_while(|p| p.exists())
        .collect();
    if files.is_empty() {
        // Nothing written (the logger never started): still say where it would have been.
        files.push(mcap_path.to_path_buf());
    }
    files
}

/// The run summary: every child's exit status and restarts, and the machine lines it printed.
fn summary(
    children: &[Supervised],
    mcap_path: &std::path::Path,
    stem: &str,
    log_dir: &std::path::Path,
) -> serde_json::Value {
    let processes: Vec<_> = children
        .iter()
        .map(|c| {
            let report = c
                .spec
                .stdout
                .as_ref()
                .and_then(|p| std::fs::read_to_string(p).ok())
                .and_then(|text| {
                    text.lines()
                        .rev()
                        .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
                });
            serde_json::json!({
                "name": c.spec.name,
                "kind": c.spec.kind,
                "pid": c.pid(),
                "exit": c.last_status.map(describe),
                "success": c.last_status.is_some_and(|s| s.success()),
                "restarts": c.restarts,
                "runs": c.runs,
                "report": report,
            })
        })
        .collect();
    serde_json::json!({
        "mcap": mcap_path,
        "mcap_files": log_files(mcap_path),
        "stem": stem,
        "log_dir": log_dir,
        "processes": processes,
    })
}

/// The state file of this `up` ([`state`]), kept up to date with its children.
struct StateRecord {
    state: state::UpState,
}

impl StateRecord {
    /// Rewrites the file with the current children. A failure is logged, not fatal: the
    /// pipeline runs without it, only `shmfusion chaos` cannot find it.
    fn update(&mut self, children: &[Supervised]) {
        self.state.children = children
            .iter()
            .map(|c| state::ChildState {
                name: c.spec.name.clone(),
                kind: c.spec.kind.to_string(),
                pid: c.running_pid(),
                restarts: c.restarts,
            })
            .collect();
        if let Err(e) = self.state.write() {
            tracing::warn!("{e:#}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::log_files;

    #[test]
    fn a_child_that_never_reports_ready_is_an_error_naming_it() {
        // `sleep` never writes READY=1.
        let spec = super::plan::ChildSpec {
            name: "sleeper".to_string(),
            kind: "imu",
            program: "/bin/sleep".into(),
            args: vec!["5".to_string()],
            stop_rank: 0,
            stdout: None,
            relay: None,
        };
        let shutdown = shmfusion_runtime::Shutdown::install().unwrap();
        let prefix = format!("readytest{}", std::process::id());
        let mut record = super::StateRecord {
            state: super::state::UpState {
                prefix: prefix.clone(),
                up_pid: std::process::id(),
                config: None,
                log_dir: "logs".into(),
                mcap: "logs/x.mcap".into(),
                epoch_ns: 0,
                children: Vec::new(),
            },
        };
        let mut children = Vec::new();
        let started = std::time::Instant::now();
        let error = super::start_all(
            vec![spec],
            std::time::Duration::from_millis(300),
            &shutdown,
            &mut children,
            &mut record,
        )
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("`sleeper` did not report ready within 300ms"),
            "{error}"
        );
        assert!(started.elapsed() < std::time::Duration::from_secs(3));
        super::stop_all(&mut children);
        super::state::UpState::remove(&prefix);
    }

    #[test]
    fn a_restarted_loggers_files_are_all_listed_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let first = dir.path().join("run.mcap");
        assert_eq!(
            log_files(&first),
            std::slice::from_ref(&first),
            "nothing written yet"
        );
        std::fs::write(&first, b"").unwrap();
        let second = dir.path().join("run.1.mcap");
        std::fs::write(&second, b"").unwrap();
        std::fs::write(dir.path().join("other.mcap"), b"").unwrap();
        assert_eq!(log_files(&first), [first, second]);
    }
}

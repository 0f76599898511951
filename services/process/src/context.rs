//! Start-up and exit of every shmfusion process.
//!
//! Each binary is `fn main() -> ExitCode { shmfusion_process::run("imu", |ctx| ...) }`: this module
//! parses the shared command line, sets up logging, loads and checks the configuration, finds the
//! process's own entry, opens the bus and maps failures to exit codes (2 for bad configuration or
//! command line, 3 for a payload-layout mismatch, 1 for anything else).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use shmfusion_config::{Config, ConfigError, Process};

use shmfusion_runtime::bus::{Bus, BusError};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::shutdown::Shutdown;
use shmfusion_runtime::wait_mode::{self, WaitMode};

/// Exit status for bad configuration or command line.
pub const EXIT_CONFIG: u8 = 2;
/// Exit status for a payload-layout mismatch with the running pipeline.
pub const EXIT_LAYOUT: u8 = 3;

/// The command line every shmfusion process accepts (`shmfusion up` passes it on).
#[derive(Debug, Parser)]
pub struct ProcessArgs {
    /// Configuration file; the embedded default when absent.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// This process's name in the configuration.
    #[arg(long)]
    pub name: String,
    /// Overrides the configuration's service prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Overrides the configuration's log directory.
    #[arg(long)]
    pub log_dir: Option<PathBuf>,
    /// `CLOCK_MONOTONIC` nanoseconds at which simulated motion starts (so that every simulated
    /// sensor of a pipeline moves together); now when absent.
    #[arg(long)]
    pub epoch_ns: Option<u64>,
    /// Stops by itself after this many seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Output file, for the processes that write one (the logger); chosen by the process when
    /// absent.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Address to listen on, for the processes that serve one (the live view); its
    /// configuration's when absent.
    #[arg(long, value_name = "ADDR")]
    pub listen: Option<std::net::SocketAddr>,
    /// How waiting loops wait: `event` (block until woken, the default) or `spin` (busy-poll;
    /// every process of the pipeline must use the same mode).
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    pub wait_mode: WaitMode,
    /// Records benchmark histograms and writes them to `DIR/{name}.json` at exit
    /// (`shmfusion bench` passes it; off otherwise).
    #[arg(long, value_name = "DIR")]
    pub bench_out: Option<PathBuf>,
}

/// Everything a process body needs.
pub struct ProcessContext {
    pub config: Config,
    pub process: Process,
    pub prefix: String,
    pub log_dir: PathBuf,
    pub epoch_ns: u64,
    pub shutdown: Shutdown,
    pub bus: Bus,
    /// `CLOCK_MONOTONIC` time at which `--duration` ends, if given.
    pub stop_at_ns: Option<u64>,
    /// `--output`, if given.
    pub output: Option<PathBuf>,
    /// `--listen`, if given.
    pub listen: Option<std::net::SocketAddr>,
    /// `--duration` in nanoseconds, if given.
    pub duration_ns: Option<u64>,
    /// Where [`ProcessContext::ready`] reports to.
    readiness: crate::readiness::Notifier,
}

impl ProcessContext {
    pub fn name(&self) -> &str {
        &self.process.name
    }

    /// Counts `--duration` from `start_ns` instead of from start-up: a fixed-rate loop that
    /// starts its schedule after connecting runs for exactly the duration.
    pub fn count_duration_from(&mut self, start_ns: u64) {
        self.stop_at_ns = self.duration_ns.map(|d| start_ns + d);
    }

    /// Tells the supervisor that this process is subscribed to everything it reads and about
    /// to enter its loop ([`crate::readiness`]); `shmfusion up` starts the publishers a reader
    /// depends on only after this. Only the first call counts.
    pub fn ready(&self) {
        self.readiness.notify();
    }

    /// `deadline_ns`, or the end of `--duration` if that comes first: what a loop sleeps to.
    pub fn bounded(&self, deadline_ns: u64) -> u64 {
        self.stop_at_ns
            .map_or(deadline_ns, |stop| deadline_ns.min(stop))
    }

    /// Sleeps until `deadline_ns`, or the end of `--duration` if that comes first (a signal
    /// cuts it short too; the loop's [`Self::should_stop`] then sees it): the one stop-bounded
    /// sleep of every loop.
    pub fn sleep_until(&self, deadline_ns: u64) {
        shmfusion_runtime::clock::sleep_until_ns(self.bounded(deadline_ns));
    }

    /// Whether the loop should end: a signal came, or `--duration` is over.
    pub fn should_stop(&self) -> bool {
        if let Some(stop) = self.stop_at_ns {
            if monotonic_ns() >= stop {
                self.shutdown.request();
            }
        }
        self.shutdown.requested()
    }
}

/// A failure that decides the exit status.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("{0}")]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Usage(String),
}

/// The environment variable that selects JSON log lines (`SHMFUSION_LOG_FORMAT=json`).
pub const LOG_FORMAT_ENV: &str = "SHMFUSION_LOG_FORMAT";

/// Whether this process logs JSON lines ([`LOG_FORMAT_ENV`]).
pub fn json_logs() -> bool {
    std::env::var(LOG_FORMAT_ENV).is_ok_and(|v| v == "json")
}

/// Whether output on stderr may be coloured: stderr is a terminal and `NO_COLOR` is not set
/// (<https://no-color.org>).
pub fn colour_stderr() -> bool {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// A `tracing` layer added beside the formatted output (`shmfusion up` forwards its own events
/// to the log channel with one).
pub type ExtraLayer =
    Box<dyn tracing_subscriber::Layer<tracing_subscriber::Registry> + Send + Sync + 'static>;

/// The log filter without `RUST_LOG`: our own lines from `info`, the libraries' (Zenoh's
/// transport, the Foxglove server's start and stop lines) only from `warn`, so that a normal
/// run prints what a user reads.
pub const DEFAULT_LOG_FILTER: &str = "info,zenoh=warn,zenoh_transport=warn,zenoh_link_tcp=warn,\
zenoh_link_tls=warn,zenoh_config=warn,zenoh_link_commons=warn,foxglove=warn";

/// Sets up `tracing`: human-readable lines on stderr, or JSON lines (with source file and line)
/// when `SHMFUSION_LOG_FORMAT=json`; `RUST_LOG` filters (default [`DEFAULT_LOG_FILTER`]).
pub fn init_logging() {
    init_logging_with(
        Some(tracing_subscriber::fmt::writer::BoxMakeWriter::new(
            std::io::stderr,
        )),
        None,
    );
}

/// [`init_logging`] writing to `writer` (`None`: no formatted output, `extra` prints), with
/// `extra` beside it.
pub fn init_logging_with(
    writer: Option<tracing_subscriber::fmt::writer::BoxMakeWriter>,
    extra: Option<ExtraLayer>,
) {
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::{EnvFilter, Layer};
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_LOG_FILTER));
    let mut layers: Vec<ExtraLayer> = Vec::new();
    if let Some(writer) = writer {
        let fmt = tracing_subscriber::fmt::layer()
            .with_writer(writer)
            .with_target(false);
        layers.push(if json_logs() {
            fmt.json().with_file(true).with_line_number(true).boxed()
        } else {
            fmt.compact().with_ansi(colour_stderr()).boxed()
        });
    }
    layers.extend(extra);
    let _ = tracing_subscriber::registry()
        .with(layers)
        .with(filter)
        .try_init();
    // iceoryx2 logs through its own logger; keep it to warnings unless asked otherwise.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
}

/// Makes every file this process creates private to its user (umask 077): the MCAP logs,
/// summaries and state files, and anything iceoryx2 creates. iceoryx2 0.10 (built without its
/// `dev_permissions` feature) already gives its shared memory, sockets and lock files mode 0600
/// and its static service files 0400; the umask makes sure no file of shmfusion is ever readable
/// or writable by another user, whatever the library or the caller's umask would allow.
pub fn private_files() {
    // SAFETY: umask only changes this process's file creation mask.
    unsafe { libc::umask(0o077) };
}

/// Parses the command line into `T`. On `--help` or `--version` it prints them and gives
/// `Err(success)`; on a usage error it prints clap's message and gives `Err(2)`.
pub fn parse_args<T: Parser>() -> Result<T, ExitCode> {
    T::try_parse().map_err(|e| {
        let _ = e.print();
        if e.use_stderr() {
            ExitCode::from(EXIT_CONFIG)
        } else {
            ExitCode::SUCCESS
        }
    })
}

/// Parses the command line, loads the configuration and opens the bus for a process of `kind`,
/// then runs `body`. Every error is logged as one line naming what was wrong.
pub fn run(kind: &str, body: impl FnOnce(ProcessContext) -> anyhow::Result<()>) -> ExitCode {
    init_logging();
    private_files();
    shmfusion_runtime::clock::use_fine_timer_slack();
    let args = match parse_args::<ProcessArgs>() {
        Ok(args) => args,
        Err(code) => return code,
    };
    let context = match start(kind, args) {
        Ok(context) => context,
        Err(e) => return report(kind, &e),
    };
    let name = context.name().to_string();
    let config = context.bus.config().clone();
    tracing::info!(process = %name, kind, prefix = %context.prefix, "started");
    let result = body(context);
    if let Err(e) = shmfusion_runtime::bench::write() {
        tracing::error!("{e:#}");
    }
    // The body owned the bus; its node is gone now. The last process of a pipeline also
    // removes the domain's management segment.
    shmfusion_runtime::bus::remove_unused_domain_segment(&config);
    match result {
        Ok(()) => {
            tracing::info!(process = %name, "stopped");
            ExitCode::SUCCESS
        }
        Err(e) => report(kind, &e),
    }
}

fn start(kind: &str, args: ProcessArgs) -> anyhow::Result<ProcessContext> {
    let config = Config::load(args.config.as_deref())?;
    let process = config.process(&args.name).cloned().ok_or_else(|| {
        StartError::Usage(format!(
            "{}: no process named `{}` (--name)",
            config.origin, args.name
        ))
    })?;
    if process.role.kind_name() != kind {
        return Err(StartError::Usage(format!(
            "{}: process `{}` is of kind `{}`, but this program runs `{kind}`",
            config.origin,
            process.name,
            process.role.kind_name()
        ))
        .into());
    }
    if let Some(d) = args.duration {
        if !shmfusion_config::limits::is_duration(d) {
            return Err(StartError::Usage(format!(
                "--duration {}: {}",
                shmfusion_config::limits::show(d),
                shmfusion_config::limits::duration_rule()
            ))
            .into());
        }
    }
    let prefix = args.prefix.unwrap_or_else(|| config.prefix.clone());
    let log_dir = args.log_dir.unwrap_or_else(|| config.log_dir.clone());
    // Publishers, subscribers and inboxes read the mode when they are made.
    wait_mode::set(args.wait_mode);
    if let Some(dir) = &args.bench_out {
        shmfusion_runtime::bench::enable(dir, &process.name);
    }
    let shutdown = Shutdown::install()?;
    let bus = Bus::open(&prefix, &process.name)?;
    let now = monotonic_ns();
    Ok(ProcessContext {
        readiness: crate::readiness::Notifier::from_env(),
        stop_at_ns: args.duration.map(|d| now + (d * 1e9) as u64),
        epoch_ns: args.epoch_ns.unwrap_or(now),
        output: args.output,
        listen: args.listen,
        duration_ns: args.duration.map(|d| (d * 1e9) as u64),
        config,
        process,
        prefix,
        log_dir,
        shutdown,
        bus,
    })
}

/// Logs `error` and picks the exit status from its kind.
fn report(kind: &str, error: &anyhow::Error) -> ExitCode {
    let code = if error.downcast_ref::<ConfigError>().is_some()
        || error.downcast_ref::<StartError>().is_some()
    {
        EXIT_CONFIG
    } else if matches!(
        error.downcast_ref::<BusError>(),
        Some(BusError::LayoutMismatch { .. } | BusError::IncompatibleType { .. })
    ) {
        EXIT_LAYOUT
    } else {
        1
    };
    tracing::error!("{kind}: {error:#}");
    ExitCode::from(code)
}

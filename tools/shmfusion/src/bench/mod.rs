//! `shmfusion bench`: measures the pipeline against the raw transport it runs on.
//!
//! In one run: a raw iceoryx2 ping-pong in both wait modes (the baseline), the real pipeline
//! started as `up` starts it with every process recording its histograms (`--bench-out`), the
//! scale series of synthetic publishers × subscribers on shmfusion's runtime, and the baseline
//! once more, so that a machine whose load changed during the run shows it. The report is a
//! table on stdout, a JSON file and a latency CDF plot; progress goes to stderr.

mod baseline;
mod bridge_hop;
mod figures;
mod helpers;
mod pipeline_phase;
mod plot;
mod procstat;
mod report;
mod scale;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use shmfusion_config::{Role, SensorKind};
use shmfusion_runtime::{Shutdown, WaitMode};

use crate::up::{check_duration, exit_code, Failure, Setup};

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Configuration file (default: the embedded config/default.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seconds the pipeline runs while it is measured.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// How waiting processes wait: block until woken (event) or busy-poll (spin).
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    pub mode: WaitMode,
    /// Where the JSON report goes (default: `<log_dir>/<run>.bench.json`).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Where the latency CDF plot goes, SVG or PNG by extension (default: `<log_dir>/<run>.bench.svg`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Runs the IMU driver and the fusion daemon at this rate instead of the configuration's
    /// (`--imu-fusion-rate 1000` checks the 1 kHz targets).
    #[arg(long, value_name = "HZ")]
    pub imu_fusion_rate: Option<f64>,
    /// Seconds of each raw ping-pong (two modes, before and after the pipeline).
    #[arg(long, default_value_t = 2.0)]
    pub baseline_secs: f64,
    /// Seconds of publishing in each cell of the scale series (1, 4, 16 × 1, 4, 16).
    #[arg(long, default_value_t = 2.0)]
    pub scale_secs: f64,
    /// Publisher and subscriber counts of the scale series; every pairing is run. At most 16
    /// subscribers (the runtime's per-service limit).
    #[arg(long, value_delimiter = ',', default_values_t = scale::SIZES)]
    pub scale_sizes: Vec<usize>,
    /// Rate of each synthetic publisher of the scale series, Hz (default: the IMU's rate).
    #[arg(long, value_name = "HZ")]
    pub scale_rate: Option<f64>,
    /// Runs the latency path (the sensor drivers, the fusion daemon, and both sides of the raw
    /// baseline) under SCHED_FIFO, so that other work on the machine cannot preempt it: the
    /// figures then show the design rather than the neighbours. Needs CAP_SYS_NICE; event mode
    /// only (a busy-polling real-time process would starve the machine).
    #[arg(long)]
    pub realtime: bool,
    /// Directory for the run's log, child outputs and report (default: the configuration's log_dir).
    #[arg(long)]
    pub log_dir: Option<PathBuf>,
    /// Service prefix (default: the configuration's prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Exits with status 1 when a target is missed (the report is written either way).
    #[arg(long)]
    pub check: bool,
    /// Also measures the hop through the network bridge (export → Zenoh over loopback TCP →
    /// import) for --bridge-secs, beside the raw iceoryx2 hop.
    #[arg(long)]
    pub bridge: bool,
    /// Seconds of publishing through the bridge (with --bridge).
    #[arg(long, default_value_t = 5.0)]
    pub bridge_secs: f64,
}

pub fn run(args: BenchArgs) -> ExitCode {
    exit_code(bench(args))
}

/// What every phase of one benchmark run shares.
pub struct Env {
    pub setup: Setup,
    pub shutdown: Shutdown,
    /// This run's working directory: every phase's figures files and child outputs.
    pub work_dir: PathBuf,
    pub mode: WaitMode,
    /// Rate of the pipeline's IMU, which the baseline and the scale series run at too.
    pub imu_rate_hz: f64,
    pub progress: ProgressBar,
    /// `--realtime`: see [`helpers::make_realtime`].
    pub realtime: bool,
}

impl Env {
    /// A fresh directory for one phase's figures.
    pub fn phase_dir(&self, name: &str) -> anyhow::Result<PathBuf> {
        let dir = self.work_dir.join(name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
        Ok(dir)
    }
}

/// A duration flag within `shmfusion_config::limits`.
fn seconds(flag: &str, value: f64) -> Result<(), Failure> {
    if shmfusion_config::limits::is_duration(value) {
        return Ok(());
    }
    Err(Failure::Usage(anyhow::anyhow!(
        "{flag} {}: {}",
        shmfusion_config::limits::show(value),
        shmfusion_config::limits::duration_rule()
    )))
}

/// A rate flag within `shmfusion_config::limits`.
fn hertz(flag: &str, value: f64) -> Result<(), Failure> {
    if shmfusion_config::limits::is_rate(value) {
        return Ok(());
    }
    Err(Failure::Usage(anyhow::anyhow!(
        "{flag} {}: {}",
        shmfusion_config::limits::show(value),
        shmfusion_config::limits::rate_rule()
    )))
}

fn bench(args: BenchArgs) -> Result<ExitCode, Failure> {
    check_duration(Some(args.duration))?;
    seconds("--baseline-secs", args.baseline_secs)?;
    seconds("--scale-secs", args.scale_secs)?;
    seconds("--bridge-secs", args.bridge_secs)?;
    if let Some(rate) = args.imu_fusion_rate {
        hertz("--imu-fusion-rate", rate)?;
    }
    if let Some(rate) = args.scale_rate {
        hertz("--scale-rate", rate)?;
    }
    if let Some(path) = &args.plot {
        plot::format_of(path).map_err(Failure::Usage)?;
    }
    if args.realtime && args.mode == WaitMode::Spin {
        return Err(Failure::Usage(anyhow::anyhow!(
            "--realtime with --mode spin: a busy-polling real-time process would starve the machine"
        )));
    }
    let max = shmfusion_runtime::bus::MAX_SUBSCRIBERS;
    if let Some(bad) = args.scale_sizes.iter().find(|&&n| n == 0 || n > max) {
        return Err(Failure::Usage(anyhow::anyhow!(
            "--scale-sizes {bad}: each count must be 1 to {max}"
        )));
    }
    let mut setup = Setup::new(
        args.config.clone(),
        args.prefix.clone(),
        args.log_dir.clone(),
    )?;
    setup.capture_stdout = true;
    // The pipeline is measured without a viewer (and without the live view's port).
    setup.live_view(Some(crate::up::LiveView::Off));
    let work_dir = setup.log_dir.join(format!("{}.bench", setup.stem));
    std::fs::create_dir_all(&work_dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", work_dir.display()))?;
    if let Some(rate) = args.imu_fusion_rate {
        setup.config_path = Some(with_fast_loop(&mut setup.config, rate, &work_dir)?);
    }
    let imu_rate_hz = setup
        .config
        .sensors()
        .find(|(_, s)| s.kind == SensorKind::Imu)
        .map_or(200.0, |(_, s)| s.rate_hz);
    // Children log warnings only unless asked otherwise, so the progress bar stays readable.
    if std::env::var_os("RUST_LOG").is_none() {
        // SAFETY: single-threaded here; no other thread reads the environment.
        unsafe { std::env::set_var("RUST_LOG", "warn") };
    }
    let shutdown =
        Shutdown::install().map_err(|e| anyhow::anyhow!("cannot install signal handlers: {e}"))?;
    let phases =
        baseline::PHASES * 2 + 1 + scale::cells(&args.scale_sizes).len() + usize::from(args.bridge);
    let progress = ProgressBar::new(phases as u64);
    progress.set_style(
        ProgressStyle::with_template("{prefix:.bold} [{bar:30}] {pos}/{len} {msg} ({elapsed})")
            .map_err(|e| anyhow::anyhow!("progress template: {e}"))?
            .progress_chars("=> "),
    );
    progress.set_prefix("bench");
    let env = Env {
        setup,
        shutdown,
        work_dir,
        mode: args.mode,
        imu_rate_hz,
        progress,
        realtime: args.realtime,
    };

    let before = baseline::run_all(&env, "before", args.baseline_secs)?;
    let pipeline = pipeline_phase::run(&env, args.duration)?;
    let scale = scale::run_all(
        &env,
        &args.scale_sizes,
        args.scale_secs,
        args.scale_rate.unwrap_or(imu_rate_hz),
    )?;
    let bridge = if args.bridge {
        Some(bridge_hop::run(&env, args.bridge_secs)?)
    } else {
        None
    };
    let after = baseline::run_all(&env, "after", args.baseline_secs)?;
    env.progress.finish_and_clear();
    if env.shutdown.requested() {
        return Err(Failure::Run(anyhow::anyhow!(
            "interrupted; no report written"
        )));
    }

    let report = report::Report {
        env: &env,
        args: &args,
        baseline_before: &before,
        baseline_after: &after,
        pipeline: &pipeline,
        scale: &scale,
        bridge: bridge.as_ref(),
    };
    let json = report.json();
    let json_path = args.json.clone().unwrap_or_else(|| {
        env.setup
            .log_dir
            .join(format!("{}.bench.json", env.setup.stem))
    });
    write_file(&json_path, format!("{json:#}\n").as_bytes())?;
    let plot_path = args.plot.clone().unwrap_or_else(|| {
        env.setup
            .log_dir
            .join(format!("{}.bench.svg", env.setup.stem))
    });
    plot::write(&plot_path, &report.cdf_series())?;
    print!("{}", report.table());
    println!("report: {}", json_path.display());
    println!("plot:   {}", plot_path.display());
    // The figures are in the report; the raw files are kept only when something failed.
    if pipeline.all_clean {
        let _ = std::fs::remove_dir_all(&env.work_dir);
        if args.check && !report.all_met() {
            tracing::error!("a target was missed (--check): see `targets` above");
            return Ok(ExitCode::FAILURE);
        }
        Ok(ExitCode::SUCCESS)
    } else {
        tracing::error!(
            "a pipeline process did not exit cleanly; its output is in {}",
            env.work_dir.display()
        );
        Ok(ExitCode::FAILURE)
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, bytes)
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))
}

/// Sets every IMU driver and fusion daemon of `config`, and the estimator every controller
/// acts on, to `rate_hz` (the whole latency path, sample to command, runs at it), and writes the
/// result where the children can read it; returns its path.
fn with_fast_loop(
    config: &mut shmfusion_config::Config,
    rate_hz: f64,
    dir: &Path,
) -> anyhow::Result<PathBuf> {
    let controlled: Vec<String> = config
        .processes
        .iter()
        .filter_map(|p| match &p.role {
            Role::Controller(c) => Some(c.estimator.clone()),
            _ => None,
        })
        .collect();
    for process in &mut config.processes {
        match &mut process.role {
            Role::Sensor(s) if s.kind == SensorKind::Imu => s.rate_hz = rate_hz,
            Role::Fusion(f) => {
                f.rate_hz = rate_hz;
                for e in f
                    .estimators
                    .iter_mut()
                    .filter(|e| controlled.contains(&e.name))
                {
                    e.rate_hz = rate_hz;
                }
            }
            _ => {}
        }
    }
    let path = dir.join("config.toml");
    write_file(&path, config.to_toml().as_bytes())?;
    // Parse it back, so a configuration the children would refuse fails here, with its message.
    shmfusion_config::Config::load(Some(&path))?;
    Ok(path)
}

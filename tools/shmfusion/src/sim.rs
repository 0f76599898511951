//! `shmfusion sim`: the configuration's simulated sensors run offline on one trajectory, as fast
//! as they compute, written as CSV with the truth (columns in `shmfusion_sim::csv`). No IPC.
//! The same seed gives the same bytes.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use shmfusion_config::{load_script, Config, Source};
use shmfusion_formats::xio;
use shmfusion_process::context::EXIT_CONFIG;
use shmfusion_sim::csv::SimCsvWriter;
use shmfusion_sim::{RigSensor, Scenario, SensorSample, Simulation};

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Trajectory: static, tilt, straight, manoeuvre, vibration, handheld, handheld-bursts, or a
    /// script file ending in .toml
    /// (default: the IMU's scenario in the configuration).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Simulated seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: f64,
    /// Seed of every sensor's random stream (default: each sensor's configured seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where to write the CSV.
    #[arg(long)]
    pub output: PathBuf,
    /// Also write the IMU samples, each with the newest magnetometer field (zeros before the
    /// first), as an x-io sensor CSV (what `replay --format xio`, imufusion and the `ahrs`
    /// package read).
    #[arg(long)]
    pub xio: Option<PathBuf>,
    /// Apply the devices' deterministic calibration errors (default: as configured).
    #[arg(long)]
    pub device_errors: Option<bool>,
    /// Configuration whose simulated sensors (rates, presets) form the rig (default: embedded).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

pub fn run(args: SimArgs) -> ExitCode {
    let plan = match plan(&args) {
        Ok(plan) => plan,
        Err(e) => {
            tracing::error!("{e:#}");
            return ExitCode::from(EXIT_CONFIG);
        }
    };
    match write(plan, &args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            ExitCode::FAILURE
        }
    }
}

/// What to simulate, checked before anything is written.
struct Plan {
    simulation: Simulation,
    samples_per_second: f64,
}

fn plan(args: &SimArgs) -> anyhow::Result<Plan> {
    if !shmfusion_config::limits::is_duration(args.duration) {
        anyhow::bail!(
            "--duration {}: {}",
            shmfusion_config::limits::show(args.duration),
            shmfusion_config::limits::duration_rule()
        );
    }
    let config = Config::load(args.config.as_deref())?;
    let sensors: Vec<_> = config
        .sensors()
        .filter(|(_, s)| s.source == Source::Sim)
        .collect();
    let Some((_, first)) = sensors.first() else {
        anyhow::bail!(
            "{}: no simulated sensor (source = \"sim\") to run",
            config.origin
        );
    };
    let seed = args.seed.unwrap_or(first.sim.seed);
    let trajectory = match &args.scenario {
        None => first.sim.scenario.trajectory(seed),
        Some(name) if name.ends_with(".toml") => load_script(name.as_ref())?,
        Some(name) => Scenario::from_name(name)
            .with_context(|| {
                format!(
                    "--scenario {name}: unknown scenario (expected {}, or a script path ending in .toml)",
                    Scenario::names().join(", ")
                )
            })?
            .trajectory(seed),
    }
    .with_gravity(config.site.gravity_m_s2());
    let device_errors = args.device_errors.unwrap_or(first.sim.device_errors);
    let rig: Vec<RigSensor> = sensors
        .iter()
        .map(|(process, s)| RigSensor {
            name: process.name.clone(),
            rate_hz: s.rate_hz,
            settings: s.sim_device(),
        })
        .collect();
    let samples_per_second = rig.iter().map(|s| s.rate_hz).sum();
    Ok(Plan {
        simulation: Simulation::new(trajectory, rig, seed, device_errors, args.duration),
        samples_per_second,
    })
}

fn write(plan: Plan, args: &SimArgs) -> anyhow::Result<()> {
    let path = &args.output;
    let with_path = |what: &str| format!("{}: {what}", path.display());
    let file = File::create(path).with_context(|| with_path("cannot create"))?;
    let mut writer =
        SimCsvWriter::new(BufWriter::new(file)).with_context(|| with_path("cannot write"))?;
    let total = (plan.samples_per_second * args.duration).ceil() as u64;
    let progress = indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} samples {eta} left")
            .expect("the template is valid"),
    );
    let mut xio = match &args.xio {
        Some(path) => Some(XioWriter::create(path)?),
        None => None,
    };
    let mut count = 0u64;
    for record in plan.simulation {
        writer
            .write(&record)
            .with_context(|| with_path("cannot write"))?;
        if let Some(xio) = &mut xio {
            xio.write(&record.measurement)?;
        }
        count += 1;
        progress.set_position(count);
    }
    progress.finish_and_clear();
    writer.finish().with_context(|| with_path("cannot write"))?;
    if let Some(xio) = xio {
        xio.finish()?;
    }
    println!(
        "{} samples, {} s simulated → {}",
        count,
        args.duration,
        path.display()
    );
    Ok(())
}

/// The x-io copy of a simulation: one row per IMU sample with the newest magnetometer field.
struct XioWriter {
    path: PathBuf,
    out: BufWriter<File>,
    field_ut: [f64; 3],
}

impl XioWriter {
    fn create(path: &std::path::Path) -> anyhow::Result<Self> {
        let with_path = |what: &str| format!("{}: {what}", path.display());
        let file = File::create(path).with_context(|| with_path("cannot create"))?;
        let mut out = BufWriter::new(file);
        writeln!(out, "{}", xio::COLUMNS.join(",")).with_context(|| with_path("cannot write"))?;
        Ok(Self {
            path: path.to_path_buf(),
            out,
            field_ut: [0.0; 3],
        })
    }

    fn write(&mut self, measurement: &SensorSample) -> anyhow::Result<()> {
        match measurement {
            SensorSample::Magnetometer(m) => self.field_ut = m.field_ut,
            SensorSample::Imu(imu) => writeln!(self.out, "{}", xio::format_row(imu, self.field_ut))
                .with_context(|| format!("{}: cannot write", self.path.display()))?,
            _ => {}
        }
        Ok(())
    }

    fn finish(mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .with_context(|| format!("{}: cannot write", self.path.display()))
    }
}

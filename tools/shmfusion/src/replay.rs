//! `shmfusion replay`: runs a configuration's estimators over a recorded (or simulated) file, with no IPC and
//! no clock, through the same engine as the fusion daemon, and writes one CSV row per
//! estimator output. The same file and configuration always give the same rows.
//!
//! Samples are handed to the engine in file time order; before the first sample of a newer time
//! the engine is advanced to the time before it, so every tick sees exactly the samples up to
//! its time (the daemon's rule).
//!
//! # Angles
//! The output's angles are shmfusion's (body FLU to ENU, Z-Y-X), except for x-io input, whose
//! angles follow imufusion's default convention so the two compare directly: the same body
//! axes (x-io's sensor frame is FLU), an NWU earth frame, so roll and pitch are identical and
//! yaw is measured from north, `yaw_NWU = yaw_ENU − 90°`.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use shmfusion_config::Config;
use shmfusion_estimators::attitude::wrap_pi;
use shmfusion_estimators::engine::{Engine, Output, Sample};
use shmfusion_formats::{
    open, open_time_ordered, sniff, Content, DeviceScale, Format, FormatError, SensorSample,
};
use shmfusion_fusion::fused::status_bits;
use shmfusion_fusion::samples::EngineSample;
use shmfusion_fusion::setup;
use shmfusion_sim::csv::SimCsvReader;

/// The file formats replay reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReplayFormat {
    /// x-io Technologies' sensor CSV (the Fusion AHRS library's example data).
    Xio,
    /// The dissertation's device lines, with the MPU-6050/HMC5883L datasheet scales.
    Device,
    /// A shmfusion MCAP log (`shmfusion up` writes them).
    Mcap,
    /// The simulator's CSV (`shmfusion sim` writes it); the truth columns are not used.
    Sim,
}

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recorded file.
    #[arg(long)]
    pub input: PathBuf,
    /// Its format (default: told from its content: the MCAP magic, x-io's header, a device
    /// line, the simulator's header).
    #[arg(long, value_enum)]
    pub format: Option<ReplayFormat>,
    /// Configuration whose (first) fusion process's estimators run (default: the embedded one).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The CSV to write: `t_s,estimator,roll_deg,pitch_deg,yaw_deg,vx,vy,vz,px,py,pz,status`.
    #[arg(long)]
    pub output: PathBuf,
}

/// The output's header line. `status` is the estimator's status bits, as in the fused-state
/// payload (`shm_types::sensor_status`, `STATUS_DIVERGED_RESET`), as a decimal integer.
pub const CSV_HEADER: &str = "t_s,estimator,roll_deg,pitch_deg,yaw_deg,vx,vy,vz,px,py,pz,status";

/// Bad records reported one by one; the rest are counted (`bad_records` in the summary).
const MAX_WARNINGS: u64 = 20;

pub fn run(args: ReplayArgs) -> ExitCode {
    match replay(&args) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(Failure::Config(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Input(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

enum Failure {
    Config(shmfusion_config::ConfigError),
    /// The input is not a recording replay can read (empty, garbage, another format, no
    /// sample in it): `file:line: what`, exit status 2.
    Input(String),
    Other(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Other(e.into())
    }
}

/// `--format`, or the format the file's content shows.
fn format_of(args: &ReplayArgs) -> Result<ReplayFormat, Failure> {
    if let Some(format) = args.format {
        return Ok(format);
    }
    let input = |e: FormatError| Failure::Input(e.to_string());
    Ok(match sniff(&args.input).map_err(input)? {
        Content::Mcap => ReplayFormat::Mcap,
        Content::Xio => ReplayFormat::Xio,
        Content::Device => ReplayFormat::Device,
        Content::Text(line) if is_sim_header(&line) => ReplayFormat::Sim,
        other => {
            return Err(input(shmfusion_formats::sniff::unknown(
                &args.input,
                &other,
                "an MCAP log, an x-io CSV, device lines or a `shmfusion sim` CSV (NMEA has no \
                 IMU samples to replay)",
            )))
        }
    })
}

/// Whether `line` is the simulator CSV's header.
fn is_sim_header(line: &str) -> bool {
    line.split(',').eq(shmfusion_sim::csv::COLUMNS)
}

/// The angles as written: shmfusion's, or imufusion's for x-io input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Convention {
    Enu,
    ImufusionNwu,
}

fn replay(args: &ReplayArgs) -> Result<serde_json::Value, Failure> {
    let config = Config::load(args.config.as_deref()).map_err(Failure::Config)?;
    let Some((fusion_name, fusion)) = setup::fusion_process(&config, None) else {
        return Err(anyhow::anyhow!(
            "{}: no process of kind fusion, so no estimator to replay",
            config.origin
        )
        .into());
    };
    let mut engine = Engine::new(&setup::engine_settings(&config, fusion)?)?;
    let names: Vec<String> = engine.estimators().map(|e| e.name.clone()).collect();
    let format = format_of(args)?;
    let convention = match format {
        ReplayFormat::Xio => Convention::ImufusionNwu,
        _ => Convention::Enu,
    };
    let records = read(&args.input, format).map_err(|e| Failure::Input(e.0))?;
    let file = std::fs::File::create(&args.output)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.output.display()))?;
    let mut csv = std::io::BufWriter::new(file);
    writeln!(csv, "{CSV_HEADER}")?;

    let mut rows = 0u64;
    let stats = drive(&mut engine, records, |outputs| {
        for o in outputs {
            write_row(&mut csv, &names[o.estimator], o, convention)?;
            rows += 1;
        }
        Ok(())
    })?;
    csv.flush()?;
    if stats.records == 0 {
        // Nothing to replay: an empty file, or none of its lines a sample.
        let _ = std::fs::remove_file(&args.output);
        return Err(Failure::Input(stats.first_error.unwrap_or_else(|| {
            format!("{}:1: no samples in the file", args.input.display())
        })));
    }
    let counts = engine.sample_counts();
    Ok(serde_json::json!({
        "input": args.input.display().to_string(),
        "output": args.output.display().to_string(),
        "fusion": fusion_name,
        "estimators": names,
        "records": stats.records,
        "bad_records": stats.bad_records,
        "rows": rows,
        "rejected": counts.iter().map(|c| c.rejected).sum::<u64>(),
        "filtered": counts.iter().map(|c| c.filtered).sum::<u64>(),
        "late": counts.iter().map(|c| c.late).sum::<u64>(),
    }))
}

/// What [`drive`] went through.
pub struct DriveStats {
    pub records: u64,
    pub bad_records: u64,
    /// The first bad record's error, `file:line: what`.
    pub first_error: Option<String>,
}

/// Hands `records` to `engine` in file time order, advancing it before each newer time (so
/// every tick sees exactly the samples up to its time, the daemon's rule), and gives every
/// batch of outputs to `on_outputs`. A bad record is reported on stderr (the first
/// [`MAX_WARNINGS`], then a count) and skipped. Progress on stderr. Replay and eval share it, so both see what the daemon would.
pub fn drive(
    engine: &mut Engine,
    records: impl Iterator<Item = anyhow::Result<Sample>>,
    mut on_outputs: impl FnMut(&[Output]) -> std::io::Result<()>,
) -> anyhow::Result<DriveStats> {
    let progress = indicatif::ProgressBar::new_spinner();
    progress.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {pos} records {msg} ({elapsed})")
            .expect("a valid template"),
    );
    let mut out: Vec<Output> = Vec::new();
    let mut stats = DriveStats {
        records: 0,
        bad_records: 0,
        first_error: None,
    };
    let mut last_t: Option<f64> = None;
    for item in records {
        let sample = match item {
            Ok(sample) => sample,
            Err(e) => {
                // One bad line is reported and skipped; what was read stays.
                stats.bad_records += 1;
                if stats.bad_records <= MAX_WARNINGS {
                    progress.suspend(|| eprintln!("warning: {e}"));
                }
                stats.first_error.get_or_insert_with(|| e.to_string());
                continue;
            }
        };
        let t = sample.t_s();
        if let Some(last) = last_t.filter(|&last| t > last) {
            engine.advance_to(last, &mut out);
            on_outputs(&out)?;
            out.clear();
        }
        last_t = Some(last_t.map_or(t, |l: f64| l.max(t)));
        engine.push(sample);
        stats.records += 1;
        if stats.records.is_multiple_of(4096) {
            progress.set_position(stats.records);
            progress.set_message(format!("t = {t:.1} s"));
        }
    }
    if let Some(last) = last_t {
        engine.advance_to(last, &mut out);
        on_outputs(&out)?;
    }
    progress.finish_and_clear();
    if stats.bad_records > MAX_WARNINGS {
        eprintln!(
            "warning: {} more bad records not shown ({} in all)",
            stats.bad_records - MAX_WARNINGS,
            stats.bad_records
        );
    }
    Ok(stats)
}

/// A recording that cannot be read at all (missing, another format, a broken header):
/// `file:line: what`.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// The file's samples in time order; a bad record is an `Err` naming file and line, and the
/// reading goes on.
pub fn read(
    path: &std::path::Path,
    format: ReplayFormat,
) -> Result<Box<dyn Iterator<Item = anyhow::Result<Sample>>>, InputError> {
    let input = |e: FormatError| InputError(e.to_string());
    let of_record = |item: Result<SensorSample, shmfusion_formats::FormatError>| {
        item.map(|record| record.engine_sample())
            .map_err(anyhow::Error::from)
    };
    Ok(match format {
        ReplayFormat::Xio => Box::new(open(path, &Format::Xio).map_err(input)?.map(of_record)),
        ReplayFormat::Device => Box::new(
            open(path, &Format::Device(DeviceScale::default()))
                .map_err(input)?
                .map(of_record),
        ),
        ReplayFormat::Mcap => Box::new(
            open_time_ordered(path, &Format::Mcap)
                .map_err(input)?
                .map(of_record),
        ),
        ReplayFormat::Sim => {
            let origin = path.display().to_string();
            let file = std::fs::File::open(path)
                .map_err(|e| InputError(format!("{origin}: cannot open: {e}")))?;
            let reader = SimCsvReader::new(std::io::BufReader::new(file), &origin)
                .map_err(|e| InputError(e.to_string()))?;
            Box::new(reader.map(|item| {
                let record = item?;
                Ok(record.measurement.engine_sample())
            }))
        }
    })
}

/// One CSV row; states the estimator does not estimate are empty fields.
fn write_row(
    csv: &mut dyn Write,
    name: &str,
    output: &Output,
    convention: Convention,
) -> std::io::Result<()> {
    let e = &output.estimate;
    let yaw = match convention {
        Convention::Enu => e.euler.yaw,
        Convention::ImufusionNwu => wrap_pi(e.euler.yaw - std::f64::consts::FRAC_PI_2),
    };
    let vector = |v: Option<nalgebra::Vector3<f64>>| match v {
        Some(v) => format!("{:.6},{:.6},{:.6}", v.x, v.y, v.z),
        None => ",,".to_string(),
    };
    writeln!(
        csv,
        "{:.6},{name},{:.6},{:.6},{:.6},{},{},{}",
        e.t_s,
        e.euler.roll.to_degrees(),
        e.euler.pitch.to_degrees(),
        yaw.to_degrees(),
        vector(e.velocity),
        vector(e.position),
        status_bits(&output.status),
    )
}

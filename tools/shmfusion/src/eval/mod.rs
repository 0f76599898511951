//! `shmfusion eval`: runs a configuration's estimators over a simulator file, exactly as
//! `shmfusion replay --format sim` does (the same engine and reading code), and measures every
//! estimator against the truth the file carries: attitude RMS and maximum, position and
//! velocity error at 10/30/60/300 s, the growth coefficient c of `err = c·t²`, the error as a
//! share of the distance travelled and the largest single-step jump. A table for people, JSON
//! (`--json`) for scripts, an error-versus-time plot (`--plot`) and a per-output CSV
//! (`--output`, with each output's status bits).

mod metrics;
mod plot;
mod truth;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use shmfusion_config::Config;
use shmfusion_estimators::attitude::wrap_pi;
use shmfusion_estimators::engine::{Engine, Output};
use shmfusion_fusion::fused::status_bits;
use shmfusion_fusion::setup;
use shmfusion_sim::csv::SimCsvReader;

use crate::replay::{self, ReplayFormat};
pub use metrics::{ErrorSample, Summary, Window, CHECKPOINTS_S};
use truth::TruthSeries;

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// A simulator CSV (`shmfusion sim` writes it), with the truth columns.
    #[arg(long)]
    pub input: PathBuf,
    /// Configuration whose (first) fusion process's estimators run (default: the embedded one).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw tilt, yaw and position error against time (.svg or .png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write every output's errors and status bits as CSV.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Leave the first seconds of each estimator out of the attitude statistics.
    #[arg(long, default_value_t = 0.0)]
    pub skip: f64,
    /// Fit c of err = c·t² over the first this-many seconds.
    #[arg(long, default_value_t = 60.0)]
    pub fit_window: f64,
}

/// Header of `--output`.
pub const CSV_HEADER: &str =
    "t_s,estimator,roll_err_deg,pitch_err_deg,yaw_err_deg,vel_err_m_s,pos_err_m,status";

pub fn run(args: EvalArgs) -> ExitCode {
    match evaluate(&args) {
        Ok(report) => {
            if args.json {
                println!("{report:#}");
            } else {
                print!("{}", table(&report));
            }
            ExitCode::SUCCESS
        }
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

enum Failure {
    /// Bad input: configuration, arguments, the file.
    Input(anyhow::Error),
    Other(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Other(e.into())
    }
}

fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(e.into())
}

/// The truth of every record of the simulator file at `path`.
fn read_truth(path: &std::path::Path) -> anyhow::Result<TruthSeries> {
    let origin = path.display().to_string();
    let file =
        std::fs::File::open(path).map_err(|e| anyhow::anyhow!("cannot open {origin}: {e}"))?;
    let reader = SimCsvReader::new(std::io::BufReader::new(file), &origin)?;
    // A bad line is skipped here; the engine's pass reports it.
    let series = TruthSeries::new(reader.filter_map(Result::ok).map(|r| r.truth).collect());
    if series.is_empty() {
        anyhow::bail!("{origin}: no records, so no truth to evaluate against");
    }
    Ok(series)
}

fn evaluate(args: &EvalArgs) -> Result<serde_json::Value, Failure> {
    for (name, value) in [("--skip", args.skip), ("--fit-window", args.fit_window)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(input(anyhow::anyhow!(
                "{name} {value}: must be a non-negative number of seconds"
            )));
        }
    }
    let config = Config::load(args.config.as_deref()).map_err(input)?;
    let Some((fusion_name, fusion)) = setup::fusion_process(&config, None) else {
        return Err(input(anyhow::anyhow!(
            "{}: no process of kind fusion, so no estimator to evaluate",
            config.origin
        )));
    };
    let mut engine =
        Engine::new(&setup::engine_settings(&config, fusion).map_err(input)?).map_err(input)?;
    let names: Vec<String> = engine.estimators().map(|e| e.name.clone()).collect();
    let truth = read_truth(&args.input).map_err(input)?;
    let records = replay::read(&args.input, ReplayFormat::Sim).map_err(input)?;
    let mut csv = match &args.output {
        Some(path) => {
            let file = std::fs::File::create(path)
                .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", path.display()))?;
            let mut w = std::io::BufWriter::new(file);
            writeln!(w, "{CSV_HEADER}")?;
            Some(w)
        }
        None => None,
    };
    let mut series: Vec<Vec<ErrorSample>> = vec![Vec::new(); names.len()];
    let stats = replay::drive(&mut engine, records, |outputs| {
        for o in outputs {
            let Some(error) = error_of(o, &truth) else {
                continue;
            };
            if let Some(w) = csv.as_mut() {
                write_row(w, &names[o.estimator], &error)?;
            }
            series[o.estimator].push(error);
        }
        Ok(())
    })?;
    if let Some(mut w) = csv {
        w.flush()?;
    }
    let window = Window {
        skip_s: args.skip,
        fit_s: args.fit_window,
    };
    let summaries: Vec<Summary> = names
        .iter()
        .zip(&series)
        .map(|(name, s)| metrics::summarise(name, s, window))
        .collect();
    if let Some(path) = &args.plot {
        let named: Vec<(String, Vec<ErrorSample>)> =
            names.iter().cloned().zip(series.iter().cloned()).collect();
        plot::draw(path, &named)
            .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", path.display()))?;
    }
    Ok(serde_json::json!({
        "input": args.input.display().to_string(),
        "fusion": fusion_name,
        "records": stats.records,
        "bad_records": stats.bad_records,
        "skip_s": args.skip,
        "estimators": summaries,
    }))
}

/// The errors of `output` against the truth at its time (none outside the file's span).
fn error_of(output: &Output, truth: &TruthSeries) -> Option<ErrorSample> {
    let e = &output.estimate;
    let at = truth.at(e.t_s)?;
    let (roll, pitch, yaw) = at.attitude.euler_angles();
    Some(ErrorSample {
        t_s: e.t_s,
        roll: wrap_pi(e.euler.roll - roll),
        pitch: wrap_pi(e.euler.pitch - pitch),
        yaw: wrap_pi(e.euler.yaw - yaw),
        velocity: e.velocity.map(|v| (v - at.velocity).norm()),
        position: e.position.map(|p| (p - at.position).norm()),
        distance_m: at.distance_m,
        status: status_bits(&output.status),
    })
}

fn write_row(w: &mut dyn Write, name: &str, e: &ErrorSample) -> std::io::Result<()> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
    writeln!(
        w,
        "{:.6},{name},{:.6},{:.6},{:.6},{},{},{}",
        e.t_s,
        e.roll.to_degrees(),
        e.pitch.to_degrees(),
        e.yaw.to_degrees(),
        opt(e.velocity),
        opt(e.position),
        e.status
    )
}

/// The report as two short tables: attitude, then navigation.
fn table(report: &serde_json::Value) -> String {
    let summaries: Vec<Summary> = report["estimators"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| serde_json::from_value(v.clone()).ok())
                .collect()
        })
        .unwrap_or_default();
    let mut out = format!(
        "{}: {} records\n{:<16} {:>15} {:>15} {:>15} {:>9} {:>6}\n",
        report["input"].as_str().unwrap_or(""),
        report["records"],
        "estimator",
        "roll RMS/max °",
        "pitch RMS/max °",
        "yaw RMS/max °",
        "jump °",
        "resets"
    );
    for s in &summaries {
        out += &format!(
            "{:<16} {:>7.3}/{:<7.3} {:>7.3}/{:<7.3} {:>7.3}/{:<7.3} {:>9.3} {:>6}\n",
            s.estimator,
            s.roll_rms_deg,
            s.roll_max_deg,
            s.pitch_rms_deg,
            s.pitch_max_deg,
            s.yaw_rms_deg,
            s.yaw_max_deg,
            s.largest_jump_deg,
            s.resets
        );
    }
    let times: Vec<String> = CHECKPOINTS_S.iter().map(|t| format!("{t}")).collect();
    out += &format!(
        "\n{:<16} {:>31} {:>31} {:>9} {:>7} {:>8}\n",
        "estimator",
        format!("position error m at {} s", times.join("/")),
        "velocity error m/s",
        "c m/s²",
        "% dist",
        "jump m"
    );
    let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
    for s in summaries.iter().filter(|s| s.largest_jump_m.is_some()) {
        let positions: Vec<String> = s.checkpoints.iter().map(|c| cell(c.position_m)).collect();
        let velocities: Vec<String> = s.checkpoints.iter().map(|c| cell(c.velocity_m_s)).collect();
        out += &format!(
            "{:<16} {:>31} {:>31} {:>9} {:>7} {:>8}\n",
            s.estimator,
            positions.join(" / "),
            velocities.join(" / "),
            s.growth_c_m_s2
                .map_or("—".to_string(), |c| format!("{c:.5}")),
            cell(s.error_percent_of_distance),
            cell(s.largest_jump_m)
        );
    }
    out
}

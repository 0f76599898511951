//! `shmfusion allan --input PATH --column NAME`: Allan deviation of one CSV column, the noise
//! fit of eq. 3.81 and, with --plot, the log-log figure.
//!
//! Memory: the CSV is read one record at a time and each sample goes straight into the
//! estimator, which keeps a bounded state (see shmfusion_analysis::allan::overlapping: a few
//! 8 MiB levels, 64 MiB for 10⁸ samples; the non-overlapping one keeps a few numbers per
//! cluster time), so no sample array is ever held.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use shmfusion_analysis::allan::{self, AllanFit, AllanPoint, Estimator, FitTerms};
use shmfusion_analysis::input::{CsvTable, InputError};

use std::fmt::Write;

use crate::analysis_input::{bad_input, emit, Input};

#[derive(Debug, clap::Args)]
pub struct AllanArgs {
    /// CSV with a header, one sample per row.
    #[arg(long)]
    pub input: PathBuf,
    /// The column to analyse.
    #[arg(long)]
    pub column: String,
    /// Sample rate (Hz); without it the rate is taken from the time column.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Time column (s) that gives the mean sample rate when --rate is not given.
    #[arg(long, default_value = "time_s")]
    pub time_column: String,
    /// Write the log-log plot (data, fit, each term) to PATH.svg or PATH.png.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print {"tau_s":[...],"adev":[...],"n":..,"b":..,"k":..,"tau_opt_s":..,"min_var":..}.
    #[arg(long)]
    pub json: bool,
    /// Use the dissertation's non-overlapping estimator (appendix Ф) instead of the overlapping one.
    #[arg(long)]
    pub non_overlapping: bool,
    /// Cluster times per decade (log-spaced).
    #[arg(long, default_value_t = 10)]
    pub per_decade: u32,
    /// Also fit the rate-ramp term R (slope +1).
    #[arg(long)]
    pub fit_r: bool,
    /// Also fit the quantization term Q (slope −1).
    #[arg(long)]
    pub fit_q: bool,
}

const COMMAND: &str = "allan";

/// The `--json` shape of the issue; r and q only when they were fitted.
#[derive(Debug, Serialize)]
struct Report<'a> {
    tau_s: Vec<f64>,
    adev: Vec<f64>,
    n: f64,
    b: f64,
    k: f64,
    tau_opt_s: Option<f64>,
    min_var: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    r: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    q: Option<f64>,
    #[serde(skip)]
    points: &'a [AllanPoint],
}

pub fn run(args: AllanArgs) -> ExitCode {
    if let Some(plot) = &args.plot {
        if plot_format(plot).is_none() {
            return bad_input(
                COMMAND,
                format!(
                    "--plot {}: expected a .svg or .png file name",
                    plot.display()
                ),
            );
        }
    }
    if let Some(rate) = args.rate {
        if !(rate.is_finite() && rate > 0.0) {
            return bad_input(
                COMMAND,
                format!("--rate: expected a rate > 0 Hz, got {rate}"),
            );
        }
    }
    let (points, samples) = match deviations(&args) {
        Ok(result) => result,
        Err(e) => return bad_input(COMMAND, e),
    };
    let terms = FitTerms {
        ramp: args.fit_r,
        quantization: args.fit_q,
    };
    let fit = match allan::fit(&points, terms) {
        Ok(fit) => fit,
        Err(e) => return bad_input(COMMAND, format!("{}: {e}", args.input.display())),
    };
    if let Some(plot) = &args.plot {
        if let Err(e) = draw(plot, &points, &fit, &args.column) {
            tracing::error!("{COMMAND}: --plot {}: {e}", plot.display());
            return ExitCode::FAILURE;
        }
    }
    let report = Report {
        tau_s: points.iter().map(|p| p.tau_s).collect(),
        adev: points.iter().map(|p| p.adev).collect(),
        n: fit.n,
        b: fit.b,
        k: fit.k,
        tau_opt_s: fit.tau_opt_s,
        min_var: fit.min_var,
        r: fit.r,
        q: fit.q,
        points: &points,
    };
    let text = if args.json {
        match serde_json::to_string(&report) {
            Ok(text) => text + "\n",
            Err(e) => {
                tracing::error!("{COMMAND}: {e}");
                return ExitCode::FAILURE;
            }
        }
    } else {
        human(&report, samples, &args)
    };
    emit(COMMAND, &text)
}

/// Streams the column into the estimator; gives the points and the sample count.
fn deviations(args: &AllanArgs) -> Result<(Vec<AllanPoint>, u64), String> {
    let input = Input::open(&args.input, "allan")?;
    let source = input.source.clone();
    let mut table = CsvTable::new(&source, input.reader).map_err(|e| e.to_string())?;
    let column = table.column(&args.column).map_err(|e| e.to_string())?;
    let time = match args.rate {
        Some(_) => None,
        None => Some(table.column(&args.time_column).map_err(|_| {
            InputError::field(
                &source,
                &args.time_column,
                "no time column to take the sample rate from: give --rate HZ or --time-column NAME",
            )
            .to_string()
        })?),
    };
    // Without --rate the rate is known only at the end: the estimator works in samples
    // (τ0 = 1) and τ is scaled afterwards.
    let mut estimator = Estimator::new(!args.non_overlapping, 1.0, args.per_decade);
    let (mut first_t, mut last_t) = (None, 0.0);
    while let Some(row) = table.next_row().map_err(|e| e.to_string())? {
        estimator.push(row.number(column).map_err(|e| e.to_string())?);
        if let Some(time) = time {
            let t = row.number(time).map_err(|e| e.to_string())?;
            if first_t.is_none() {
                first_t = Some(t);
            } else if t <= last_t {
                return Err(row
                    .error(
                        time,
                        format!("time {t} does not increase (previous {last_t})"),
                    )
                    .to_string());
            }
            last_t = t;
        }
    }
    input.progress.finish_and_clear();
    let samples = estimator.samples();
    let tau0 = match (args.rate, first_t) {
        (Some(rate), _) => 1.0 / rate,
        (None, Some(t0)) if samples > 1 => (last_t - t0) / (samples - 1) as f64,
        _ => {
            return Err(InputError::whole(
                &source,
                "need at least 2 samples to take the rate from the time column",
            )
            .to_string())
        }
    };
    let points: Vec<AllanPoint> = estimator
        .finish()
        .into_iter()
        .map(|p| AllanPoint {
            tau_s: p.m as f64 * tau0,
            ..p
        })
        .collect();
    if points.len() < 3 {
        return Err(InputError::whole(
            &source,
            format!(
                "{samples} samples give {} cluster times: too short for an Allan analysis",
                points.len()
            ),
        )
        .to_string());
    }
    Ok((points, samples))
}

fn human(report: &Report<'_>, samples: u64, args: &AllanArgs) -> String {
    let mut out = String::new();
    let estimator = if args.non_overlapping {
        "non-overlapping"
    } else {
        "overlapping"
    };
    let _ = writeln!(
        out,
        "{} of {}: {samples} samples, {estimator} Allan deviation",
        args.column,
        args.input.display()
    );
    let _ = writeln!(out, "{:>14} {:>14} {:>10}", "tau_s", "adev", "terms");
    for p in report.points {
        let _ = writeln!(out, "{:>14.6e} {:>14.6e} {:>10}", p.tau_s, p.adev, p.terms);
    }
    let _ = writeln!(
        out,
        "fit of eq. 3.81 (units of the column; N per √s = per √Hz):"
    );
    let _ = writeln!(
        out,
        "  N (white noise / random walk of the integral) = {:.6e}",
        report.n
    );
    let _ = writeln!(
        out,
        "  B (bias instability)                          = {:.6e}",
        report.b
    );
    let _ = writeln!(
        out,
        "  K (random walk of the rate)                   = {:.6e}",
        report.k
    );
    if let Some(r) = report.r {
        let _ = writeln!(
            out,
            "  R (rate ramp)                                 = {r:.6e}"
        );
    }
    if let Some(q) = report.q {
        let _ = writeln!(
            out,
            "  Q (quantization)                              = {q:.6e}"
        );
    }
    match report.tau_opt_s {
        Some(t) => {
            let _ = writeln!(out, "  optimal averaging time √3·N/K = {t:.6} s");
        }
        None => {
            let _ = writeln!(
                out,
                "  optimal averaging time: none (no random walk found, K = 0)"
            );
        }
    }
    let _ = writeln!(
        out,
        "  minimum variance 2KN/√3 + B²·2ln2/π = {:.6e} (σ = {:.6e})",
        report.min_var,
        report.min_var.sqrt()
    );
    let r = allan::read_offs(report.points);
    let show = |v: Option<f64>| v.map_or("outside the data".to_string(), |v| format!("{v:.6e}"));
    let _ = writeln!(
        out,
        "read-offs: N = σ(1 s) = {}, K = σ(3 s) = {}",
        show(r.n_at_1s),
        show(r.k_at_3s)
    );
    if let (Some(b), Some(t)) = (r.b_from_min, r.tau_min_s) {
        let _ = writeln!(
            out,
            "           B = σ_min/0.664 = {b:.6e} (σ_min at τ = {t:.4} s)"
        );
    }
    out
}

#[derive(Debug, Clone, Copy)]
enum PlotFormat {
    Svg,
    Png,
}

fn plot_format(path: &Path) -> Option<PlotFormat> {
    match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
        "svg" => Some(PlotFormat::Svg),
        "png" => Some(PlotFormat::Png),
        _ => None,
    }
}

fn draw(path: &Path, points: &[AllanPoint], fit: &AllanFit, column: &str) -> Result<(), String> {
    let size = (900, 600);
    crate::font::register();
    match plot_format(path) {
        Some(PlotFormat::Svg) => chart(
            SVGBackend::new(path, size).into_drawing_area(),
            points,
            fit,
            column,
        ),
        Some(PlotFormat::Png) => chart(
            BitMapBackend::new(path, size).into_drawing_area(),
            points,
            fit,
            column,
        ),
        None => Err("expected .svg or .png".into()),
    }
}

const TERM_COLORS: [RGBColor; 5] = [
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
];

fn chart<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    points: &[AllanPoint],
    fit: &AllanFit,
    column: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.fill(&WHITE).map_err(e)?;
    let tau_lo = points.first().map_or(1.0, |p| p.tau_s);
    let tau_hi = points.last().map_or(10.0, |p| p.tau_s);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for p in points {
        lo = lo.min(p.adev);
        hi = hi.max(p.adev);
    }
    let (y_lo, y_hi) = (lo / 3.0, hi * 3.0);
    let mut chart = ChartBuilder::on(&area)
        .caption(format!("Allan deviation of {column}"), ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((tau_lo..tau_hi).log_scale(), (y_lo..y_hi).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("τ (s)")
        .y_desc("σ(τ)")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(e)?;
    // 200 log-spaced τ for the curves.
    let taus: Vec<f64> = (0..=200)
        .map(|i| tau_lo * (tau_hi / tau_lo).powf(i as f64 / 200.0))
        .collect();
    let names = fit.terms(1.0);
    for (index, (name, _)) in names.iter().enumerate() {
        let color = TERM_COLORS[index % TERM_COLORS.len()];
        let line: Vec<(f64, f64)> = taus
            .iter()
            .map(|&t| (t, fit.terms(t)[index].1.sqrt()))
            .filter(|(_, s)| *s >= y_lo && *s <= y_hi)
            .collect();
        if line.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(line, color.stroke_width(1)))
            .map_err(e)?
            .label(format!("{name} term"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart
        .draw_series(LineSeries::new(
            taus.iter().map(|&t| (t, fit.variance(t).sqrt())),
            BLACK.stroke_width(2),
        ))
        .map_err(e)?
        .label("fit (eq. 3.81)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(
            points
                .iter()
                .map(|p| Circle::new((p.tau_s, p.adev), 3, RED.filled())),
        )
        .map_err(e)?
        .label("data")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RED.filled()));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    area.present().map_err(e)?;
    Ok(())
}

//! `shmfusion plan-rates --rates LIST [--links PATH]`: the sampling-rate planner of §4.4 and
//! the polling program of the best variant. `--json` output loads with
//! `shmfusion_analysis::rates::PollingProgram::load`.

use std::path::PathBuf;
use std::process::ExitCode;

use shmfusion_analysis::rates::{self, RatePlan, Sensor};

use std::fmt::Write;

use crate::analysis_input::{bad_input, emit, Input};

#[derive(Debug, clap::Args)]
pub struct PlanRatesArgs {
    /// Per-sensor rates in Hz: `15,25,27` or `accel=100,gyro=200` (required without --links).
    #[arg(long, required_unless_present = "links")]
    pub rates: Option<String>,
    /// Sensor×actuator matrix CSV: header `sensor,<actuator>,…`, each cell the rate (Hz) that
    /// actuator needs from that sensor, empty or 0 for no link; each sensor takes the largest.
    #[arg(long, conflicts_with = "rates")]
    pub links: Option<PathBuf>,
    /// Extra f_min candidates (Hz) to evaluate besides the breakpoints f_i/k.
    #[arg(long, value_delimiter = ',')]
    pub f_min: Vec<f64>,
    /// Print the plan as JSON (f_sum_hz, variants, best, program).
    #[arg(long)]
    pub json: bool,
}

const COMMAND: &str = "plan-rates";

pub fn run(args: PlanRatesArgs) -> ExitCode {
    let sensors = match sensors(&args) {
        Ok(sensors) => sensors,
        Err(e) => return bad_input(COMMAND, e),
    };
    if let Some(f) = args.f_min.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return bad_input(COMMAND, format!("--f-min: expected rates > 0 Hz, got {f}"));
    }
    let plan = match rates::plan(&sensors, &args.f_min) {
        Ok(plan) => plan,
        Err(e) => return bad_input(COMMAND, e),
    };
    if plan.variants.iter().any(|v| !v.exact) {
        tracing::warn!("{COMMAND}: the placement search hit its limit on some variant: its k_d2 is not proven optimal");
    }
    let text = if args.json {
        match serde_json::to_string(&plan) {
            Ok(text) => text + "\n",
            Err(e) => {
                tracing::error!("{COMMAND}: {e}");
                return ExitCode::FAILURE;
            }
        }
    } else {
        human(&plan, &sensors)
    };
    emit(COMMAND, &text)
}

fn sensors(args: &PlanRatesArgs) -> Result<Vec<Sensor>, String> {
    match (&args.rates, &args.links) {
        (Some(list), None) => rates::parse_rates(list),
        (None, Some(path)) => {
            let input = Input::open(path, "links")?;
            rates::read_links(&input.source, input.reader).map_err(|e| e.to_string())
        }
        _ => Err("give either --rates or --links".into()),
    }
}

fn human(plan: &RatePlan, sensors: &[Sensor]) -> String {
    let mut out = String::new();
    let names: Vec<String> = sensors
        .iter()
        .map(|s| format!("{}={}", s.name, s.rate_hz))
        .collect();
    let _ = writeln!(
        out,
        "sensors: {} (f_Σ = {} Hz)",
        names.join(", "),
        plan.f_sum_hz
    );
    let _ = writeln!(
        out,
        "{:>10} {:<24} {:>10} {:>8} {:>5} {:>8} {:>10} {:>8}",
        "f_min_hz", "polls", "f_sum1_hz", "ratio1", "l_sum", "k_d2", "f_sum2_hz", "ratio2"
    );
    for v in &plan.variants {
        let polls: Vec<String> = v.polls.iter().map(u32::to_string).collect();
        let mark = if v == &plan.best { "  <- best" } else { "" };
        let _ = writeln!(
            out,
            "{:>10.4} {:<24} {:>10.3} {:>8.4} {:>5} {:>8.4} {:>10.3} {:>8.4}{mark}",
            v.f_min_hz,
            polls.join(","),
            v.f_sum1_hz,
            v.ratio1,
            v.l_sum,
            v.k_d2,
            v.f_sum2_hz,
            v.f_sum2_hz / plan.f_sum_hz
        );
    }
    let best = &plan.best;
    let _ = writeln!(
        out,
        "program: {} slots at {:.3} Hz (cycle {:.6} s):",
        best.l_sum,
        best.f_sum2_hz,
        f64::from(best.l_sum) / best.f_sum2_hz
    );
    for slot in &plan.program {
        let _ = writeln!(
            out,
            "  {:>3}  {:>10.6} s  {}",
            slot.slot, slot.time_s, slot.sensor
        );
    }
    out
}

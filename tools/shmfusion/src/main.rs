//! `shmfusion`: the command-line front end. `shmfusion up` (or plain `shmfusion`) starts the
//! pipeline of a configuration, every part its own process, and supervises it.

mod allan;
mod analysis_input;
mod bench;
mod calibrate;
mod chaos;
mod eval;
mod plan_rates;
mod replay;
mod sim;
mod up;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "shmfusion",
    version,
    about = "Sensor fusion over iceoryx2 shared memory",
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Start every process of a configuration and supervise them until Ctrl-C, SIGTERM or
    /// --duration.
    Up(UpArgs),
    /// Inject a fault into a running pipeline: kill, stop, stall, flood or corrupt a process.
    Chaos(chaos::ChaosArgs),
    /// Run the configured estimators over a recorded file (no IPC) and write their outputs as CSV.
    Replay(replay::ReplayArgs),
    /// Run the configured estimators over a simulator file and measure them against its truth:
    /// attitude RMS/max, position and velocity error over time, growth c of err = c·t².
    Eval(eval::EvalArgs),
    /// Simulate the configured sensors offline on a trajectory and write samples and truth as
    /// CSV (no IPC; the same seed gives the same bytes).
    Sim(sim::SimArgs),
    /// Fit the calibration model of an accelerometer, gyro or magnetometer (§6.3) and print
    /// its configuration block.
    Calibrate(calibrate::CalibrateArgs),
    /// Allan deviation of a recorded column and the noise fit of eq. 3.81.
    Allan(allan::AllanArgs),
    /// Plan sensor polling rates and the polling program (§4.4).
    PlanRates(plan_rates::PlanRatesArgs),
    /// Measure hop latency, fusion timing, CPU and memory of the pipeline against a raw
    /// iceoryx2 baseline in the same run; print a table, write JSON and a latency CDF plot.
    Bench(bench::BenchArgs),
}

#[derive(Debug, Default, clap::Args)]
pub struct UpArgs {
    /// Configuration file (default: the embedded config/default.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Stop after this many seconds of running pipeline.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Directory for the MCAP log and the run summary (default: the configuration's log_dir).
    #[arg(long)]
    pub log_dir: Option<PathBuf>,
    /// Service prefix (default: the configuration's prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Where the live view (Foxglove WebSocket server) listens, overriding the configuration's
    /// (127.0.0.1:8765 by default: this machine only; 0.0.0.0:8765 for every network), or `off`.
    #[arg(long, value_name = "ADDR|off", value_parser = up::parse_live_view)]
    pub foxglove: Option<up::LiveView>,
}

/// Prints a command-line or configuration error as clap prints its own: `error: …` and a
/// pointer to `--help`, with nothing else on the line.
pub fn usage_error(message: &str) {
    let label = if shmfusion_runtime::process::colour_stderr() {
        "\x1b[1;31merror:\x1b[0m"
    } else {
        "error:"
    };
    up::console::global().print(&format!(
        "{label} {message}\n\nFor more information, try '--help'.\n"
    ));
}

fn main() -> ExitCode {
    // Human lines are printed by OwnEvents in the children's form; JSON lines by tracing's own
    // formatter. Both go through the console, which keeps the health table in place.
    let json = shmfusion_runtime::process::json_logs();
    shmfusion_runtime::process::init_logging_with(
        json.then(up::console::make_writer),
        Some(Box::new(up::relay::OwnEvents { print: !json })),
    );
    shmfusion_runtime::process::private_files();
    let cli = match shmfusion_runtime::process::parse_args::<Cli>() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    match cli.command {
        Command::Up(args) => up::run(args),
        Command::Chaos(args) => chaos::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Allan(args) => allan::run(args),
        Command::PlanRates(args) => plan_rates::run(args),
        Command::Bench(args) => bench::run(args),
    }
}

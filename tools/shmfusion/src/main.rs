//! `shmfusion`: the command-line front end. `shmfusion up` (or plain `shmfusion`) starts the
//! pipeline of a configuration, every part its own process, and supervises it.

mod allan;
mod analysis_input;
mod bench;
mod bridge;
mod calibrate;
mod chaos;
mod eval;
mod font;
mod plan_rates;
mod replay;
mod sim;
mod topic;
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
    /// Print one channel's samples as they come (as `ros2 topic echo`): CHANNEL is
    /// `{channel}/{process}`, e.g. `fused/complementary`.
    Echo(topic::echo::EchoArgs),
    /// Bridge channels to and from other hosts over Zenoh: export this pipeline's, import
    /// another's (also a process kind, `kind = "bridge"`).
    Bridge(bridge::BridgeArgs),
    /// Print one channel's rate once a second (as `ros2 topic hz`).
    Hz(topic::hz::HzArgs),
}

#[derive(Debug, clap::Args)]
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
    /// A child that exits more often than this within --restart-window is not restarted
    /// again: `up` stops the pipeline with an error naming it and quoting its last lines.
    #[arg(long, default_value_t = 5)]
    pub restart_limit: u32,
    /// The window of --restart-limit, seconds.
    #[arg(long, default_value_t = 30.0, value_parser = positive_seconds)]
    pub restart_window: f64,
    /// How long a child may take from its start to reporting that it is subscribed and in its
    /// loop, seconds; longer is an error at start-up (and a crash later).
    #[arg(long, default_value_t = 10.0, value_parser = positive_seconds)]
    pub ready_timeout: f64,
    /// Where the live view (Foxglove WebSocket server) listens, overriding the configuration's
    /// (127.0.0.1:8765 by default: this machine only; 0.0.0.0:8765 for every network), or `off`.
    #[arg(long, value_name = "ADDR|off", value_parser = up::parse_live_view)]
    pub foxglove: Option<up::LiveView>,
}

impl Default for UpArgs {
    fn default() -> Self {
        let supervision = up::Supervision::default();
        let limit = supervision.restart;
        Self {
            config: None,
            duration: None,
            log_dir: None,
            prefix: None,
            restart_limit: limit.burst,
            restart_window: limit.window.as_secs_f64(),
            ready_timeout: supervision.ready_timeout.as_secs_f64(),
            foxglove: None,
        }
    }
}

/// A finite, positive number of seconds no longer than a year (so that every time computed
/// from it fits).
fn positive_seconds(text: &str) -> Result<f64, String> {
    let value: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if value.is_finite() && value > 0.0 && value <= 365.0 * 86_400.0 {
        Ok(value)
    } else {
        Err(format!(
            "{value}: must be a positive number of seconds, at most a year"
        ))
    }
}

/// Prints a command-line or configuration error as clap prints its own: `error: …` and a
/// pointer to `--help`, with nothing else on the line.
pub fn usage_error(message: &str) {
    let label = if shmfusion_process::context::colour_stderr() {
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
    let json = shmfusion_process::context::json_logs();
    shmfusion_process::context::init_logging_with(
        json.then(up::console::make_writer),
        Some(Box::new(up::relay::OwnEvents { print: !json })),
    );
    shmfusion_process::context::private_files();
    let cli = match shmfusion_process::context::parse_args::<Cli>() {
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
        Command::Echo(args) => topic::echo::run(args),
        Command::Bridge(args) => bridge::run(args),
        Command::Hz(args) => topic::hz::run(args),
    }
}

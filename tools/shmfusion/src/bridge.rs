//! `shmfusion bridge`: the network bridge from the command line, with the keys of a
//! `[process.bridge]` table as options (the same checks, the same program code). Imported
//! channels reach `echo` this way; for the logger and health monitor to know them, configure
//! the bridge as a process (README, "Two machines").

use std::path::PathBuf;
use std::process::ExitCode;

use shmfusion_config::{BridgeSettings, Config, WireEncoding, ZenohMode};
use shmfusion_runtime::{Bus, Shutdown};

use crate::up::{check_duration, exit_code, Failure};

#[derive(Debug, clap::Args)]
pub struct BridgeArgs {
    /// This pipeline's prefix (default: the configuration's prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Endpoint to listen on (repeatable), e.g. tcp/127.0.0.1:7447 or tls/0.0.0.0:7447; default
    /// tcp/127.0.0.1:7447 when neither --listen nor --connect is given.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Endpoint of a peer (or, with --mode client, a router) to connect to (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// `{channel}/{process}` pattern of this pipeline's channels to publish (repeatable):
    /// fused/**, health/*, imu/imu.
    #[arg(long, value_name = "PATTERN")]
    pub export: Vec<String>,
    /// `{remote prefix}/{channel}/{process}` pattern to republish here (repeatable):
    /// robot/fused/**.
    #[arg(long, value_name = "PATTERN")]
    pub import: Vec<String>,
    /// How exported samples are encoded.
    #[arg(long, value_enum, default_value_t = EncodingArg::Bincode)]
    pub encoding: EncodingArg,
    /// Zenoh session mode.
    #[arg(long, value_enum, default_value_t = ModeArg::Peer)]
    pub mode: ModeArg,
    /// A Zenoh configuration file (TLS certificates, access control); --mode, --listen and
    /// --connect override its own.
    #[arg(long, value_name = "PATH")]
    pub zenoh_config: Option<PathBuf>,
    /// This pipeline's configuration: what may be exported (default: the embedded one).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The remote pipeline's configuration: what is imported, at which rates (default: the
    /// embedded one).
    #[arg(long)]
    pub remote_config: Option<PathBuf>,
    /// Bound of each of the bridge's queues, samples; a full queue drops (counted).
    #[arg(long, default_value_t = shmfusion_config::bridge::DEFAULT_QUEUE_SAMPLES)]
    pub queue_samples: usize,
    /// Name of this bridge's iceoryx2 node.
    #[arg(long, default_value = "bridge")]
    pub name: String,
    /// Stops after this many seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EncodingArg {
    Bincode,
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    Peer,
    Client,
}

pub fn run(args: BridgeArgs) -> ExitCode {
    exit_code(bridge(args))
}

fn usage(e: impl std::fmt::Display) -> Failure {
    Failure::Usage(anyhow::anyhow!("{e}"))
}

fn bridge(args: BridgeArgs) -> Result<ExitCode, Failure> {
    check_duration(args.duration)?;
    let config = Config::load(args.config.as_deref()).map_err(usage)?;
    let remote = Config::load(args.remote_config.as_deref()).map_err(usage)?;
    let mut settings = BridgeSettings {
        mode: match args.mode {
            ModeArg::Peer => ZenohMode::Peer,
            ModeArg::Client => ZenohMode::Client,
        },
        listen: args.listen,
        connect: args.connect,
        export: args.export,
        import: args.import,
        remote_config: args.remote_config,
        encoding: match args.encoding {
            EncodingArg::Bincode => WireEncoding::Bincode,
            EncodingArg::Json => WireEncoding::Json,
        },
        zenoh_config: args.zenoh_config,
        queue_samples: args.queue_samples,
        imported: Vec::new(),
    };
    if settings.export.is_empty() && settings.import.is_empty() {
        return Err(usage(
            "nothing to bridge: give --export or --import patterns",
        ));
    }
    settings.check(&config, &remote).map_err(usage)?;
    let prefix = args.prefix.unwrap_or_else(|| config.prefix.clone());
    let shutdown = Shutdown::install().map_err(|e| Failure::Run(e.into()))?;
    let bus = Bus::open(&prefix, &args.name).map_err(|e| match e {
        shmfusion_runtime::BusError::BadPrefix(_) | shmfusion_runtime::BusError::Node { .. } => {
            usage(e)
        }
        e => Failure::Run(e.into()),
    })?;
    let stop_at_ns = args
        .duration
        .map(|d| shmfusion_runtime::clock::monotonic_ns() + (d * 1e9) as u64);
    let result = shmfusion_bridge::run(
        shmfusion_bridge::Bridge {
            bus: &bus,
            config: &config,
            settings: &settings,
            shutdown,
            stop_at_ns,
        },
        || {},
    );
    bus.close();
    let counts = result?;
    println!("{counts}");
    Ok(ExitCode::SUCCESS)
}

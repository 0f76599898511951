//! What `up` starts: one child per configured process, in an order that has every subscriber
//! waiting before its publishers start.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use shmfusion_config::{Config, Role, Source};

use super::relay::Relay;

/// One process to start.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    pub name: String,
    pub kind: &'static str,
    pub program: PathBuf,
    pub args: Vec<String>,
    /// Stop order: higher stops first.
    pub stop_rank: u8,
    /// Where its standard output goes (`None`: the health table, to the console).
    pub stdout: Option<PathBuf>,
    /// Where its log lines (stderr) and table go: `up`'s console and log bus (`None`:
    /// inherited, as `bench` runs them).
    pub relay: Option<Relay>,
}

/// Start order (and reverse stop order): the readers first, each started when the one before
/// reported ready, then the drivers, so no sample is queued before its reader runs and none is
/// lost to a late subscription. The logger comes first so it records from the start; the fusion
/// daemon before the controller that reads its states. A bridge reads (exports) what the
/// fusion daemon and the drivers publish, and publishes (imports) what the logger and health
/// monitor read, so it comes after those and before the drivers. Replay drivers come before everything:
/// their services must be created lossless before a subscriber opens them, and they hold their
/// first sample until their subscribers are there (`wait_for_subscribers`).
fn start_rank(role: &Role) -> u8 {
    match role {
        Role::Sensor(sensor) if sensor.source == Source::Replay => 0,
        Role::Logger(_) => 1,
        Role::Health(_) | Role::Foxglove(_) => 2,
        Role::Fusion(_) => 3,
        Role::Controller(_) | Role::Bridge(_) => 4,
        Role::Sensor(_) => 5,
    }
}

/// Stop order, higher first: the reverse of the start order, except that the health monitor
/// stops first, so that a clean stop is not reported as every publisher dying.
fn stop_rank(role: &Role) -> u8 {
    match role {
        Role::Health(_) => u8::MAX,
        _ => start_rank(role),
    }
}

/// The shared settings of one run.
pub struct Run<'a> {
    pub config: &'a Config,
    pub config_path: Option<&'a Path>,
    pub prefix: &'a str,
    pub log_dir: &'a Path,
    pub mcap_path: &'a Path,
    pub stem: &'a str,
    pub epoch_ns: u64,
    pub bin_dir: &'a Path,
    /// Passed to every child after its own arguments (`shmfusion bench`: wait mode, bench output).
    pub extra_args: &'a [String],
    /// Sends every child's standard output to its file, the health table's too (`bench`, whose
    /// own output is the report).
    pub capture_stdout: bool,
    /// The live view's address, overriding its configuration's (`up --foxglove ADDR`).
    pub listen: Option<SocketAddr>,
    pub relay: Option<Relay>,
}

/// The children of `run`, in start order.
pub fn children(run: &Run) -> anyhow::Result<Vec<ChildSpec>> {
    let mut specs = Vec::new();
    for process in &run.config.processes {
        let kind = process.role.kind_name();
        let program = run.bin_dir.join(format!("shmfusion-{kind}"));
        if !program.is_file() {
            anyhow::bail!(
                "cannot find the `{kind}` program at {} (build the workspace first: cargo build)",
                program.display()
            );
        }
        let mut args = vec![
            "--name".to_string(),
            process.name.clone(),
            "--prefix".to_string(),
            run.prefix.to_string(),
            "--log-dir".to_string(),
            run.log_dir.display().to_string(),
            "--epoch-ns".to_string(),
            run.epoch_ns.to_string(),
        ];
        if let Some(path) = run.config_path {
            args.extend(["--config".to_string(), path.display().to_string()]);
        }
        if matches!(process.role, Role::Logger(_)) {
            args.extend(["--output".to_string(), run.mcap_path.display().to_string()]);
        }
        if let (Role::Foxglove(_), Some(listen)) = (&process.role, run.listen) {
            args.extend(["--listen".to_string(), listen.to_string()]);
        }
        args.extend(run.extra_args.iter().cloned());
        let stdout = match process.role {
            Role::Health(_) if !run.capture_stdout => None,
            _ => Some(
                run.log_dir
                    .join(format!("{}.{}.out", run.stem, process.name)),
            ),
        };
        specs.push((
            start_rank(&process.role),
            ChildSpec {
                name: process.name.clone(),
                kind,
                program,
                args,
                stop_rank: stop_rank(&process.role),
                stdout,
                relay: run.relay.clone(),
            },
        ));
    }
    specs.sort_by_key(|(rank, _)| *rank);
    Ok(specs.into_iter().map(|(_, spec)| spec).collect())
}

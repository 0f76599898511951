//! `shmfusion echo` and `shmfusion hz`: one channel of a running pipeline, as `ros2 topic echo`
//! and `ros2 topic hz` show a topic. Both read through the runtime's subscribers, so they see
//! what the logger sees, imported channels included.

pub mod echo;
pub mod hz;

use std::path::PathBuf;

use shm_types::Channel;
use shmfusion_config::channels::PublishedChannel;
use shmfusion_config::Config;
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::{Bus, Shutdown};

use crate::up::Failure;

/// How often the channel's queue is drained (it holds 512 samples, 2.5 s of the IMU).
const POLL_PERIOD_NS: u64 = 5_000_000;

/// What both commands take.
#[derive(Debug, clap::Args)]
pub struct ChannelArgs {
    /// `{channel}/{process}`, e.g. `imu/imu`, `fused/complementary`, `health/health`.
    pub channel: String,
    /// Prefix of the running pipeline (default: the configuration's prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Configuration whose prefix is the default (default: the embedded one).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Stops after this many seconds (default: until Ctrl-C).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
}

/// `{channel}/{owner}` as a channel to subscribe to.
pub fn parse_channel(text: &str) -> Result<PublishedChannel, String> {
    let names: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
    let Some((channel, owner)) = text.split_once('/') else {
        return Err(format!(
            "`{text}`: expected CHANNEL/PROCESS, e.g. imu/imu or fused/complementary (channels: {})",
            names.join(", ")
        ));
    };
    let Some(channel) = Channel::from_name(channel) else {
        return Err(format!(
            "`{text}`: `{channel}` is no channel (expected one of {})",
            names.join(", ")
        ));
    };
    if owner.is_empty()
        || owner.len() > 32
        || !owner
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        return Err(format!(
            "`{text}`: `{owner}` is no process name (1 to 32 of A-Z, a-z, 0-9, '_', '-')"
        ));
    }
    Ok(PublishedChannel {
        channel,
        owner: owner.to_string(),
        process: owner.to_string(),
        rate_hz: 0.0,
        imported_from: None,
    })
}

/// A subscription to one channel, drained on a fixed period until Ctrl-C or `--duration`.
pub struct Tap {
    pub subscriber: Box<dyn AnySubscriber>,
    bus: Option<Bus>,
    shutdown: Shutdown,
    stop_at_ns: Option<u64>,
    next_ns: u64,
}

impl Tap {
    pub fn open(args: &ChannelArgs) -> Result<Self, Failure> {
        let published =
            parse_channel(&args.channel).map_err(|e| Failure::Usage(anyhow::anyhow!(e)))?;
        crate::up::check_duration(args.duration)?;
        let config = Config::load(args.config.as_deref())
            .map_err(|e| Failure::Usage(anyhow::Error::new(e)))?;
        let prefix = args.prefix.clone().unwrap_or(config.prefix);
        let shutdown = Shutdown::install().map_err(|e| Failure::Run(e.into()))?;
        let name = format!("shmfusion-tap-{}", std::process::id());
        let bus = Bus::open(&prefix, &name).map_err(|e| match e {
            shmfusion_runtime::BusError::BadPrefix(_) => Failure::Usage(e.into()),
            e => Failure::Run(e.into()),
        })?;
        let subscriber = any_subscriber::subscribe(&bus, &published)
            .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", published.path())))?;
        let now = monotonic_ns();
        Ok(Self {
            subscriber,
            bus: Some(bus),
            shutdown,
            stop_at_ns: args.duration.map(|d| now + (d * 1e9) as u64),
            next_ns: now,
        })
    }

    /// Waits for the next drain; false when it is time to stop.
    pub fn wait(&mut self) -> bool {
        if self.stopped() {
            return false;
        }
        self.next_ns += POLL_PERIOD_NS;
        let deadline = self
            .stop_at_ns
            .map_or(self.next_ns, |s| s.min(self.next_ns));
        sleep_until_ns(deadline);
        !self.stopped()
    }

    fn stopped(&self) -> bool {
        self.shutdown.requested() || self.stop_at_ns.is_some_and(|s| monotonic_ns() >= s)
    }

    /// Leaves the pipeline (removing the domain's last file when this was its last node).
    pub fn close(mut self) {
        let bus = self.bus.take();
        drop(self.subscriber);
        if let Some(bus) = bus {
            bus.close();
        }
    }
}

/// Whether writing to stdout failed because the reader went away (`| head`): a normal end.
pub fn reader_gone(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::BrokenPipe
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_are_named_channel_slash_process() {
        let c = parse_channel("fused/complementary").unwrap();
        assert_eq!(c.channel, Channel::Fused);
        assert_eq!(c.owner, "complementary");
        assert!(parse_channel("imu")
            .unwrap_err()
            .contains("CHANNEL/PROCESS"));
        assert!(parse_channel("nope/imu")
            .unwrap_err()
            .contains("no channel"));
        assert!(parse_channel("imu/").is_err());
        assert!(parse_channel("imu/a/b").is_err());
    }
}

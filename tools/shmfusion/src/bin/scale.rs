//! `shmfusion-scale`: synthetic sensors and readers for the scale series of `shmfusion bench`.
//!
//! Built on shmfusion's own runtime (its publishers, subscribers and inbox), so the figures are
//! those of shmfusion's transport layer. `--role publish` runs `--publishers N` IMU-sized
//! channels, each its own service as a real sensor's is (`scale-0` … `scale-{N-1}`), staggered
//! evenly over the period at `--rate` each; it starts when every channel has `--subscribers M`
//! readers, so every sample it sends is due at every reader. `--role subscribe` reads all N
//! channels in one inbox until SIGTERM. Every reader records its hops and gaps through
//! `--bench-out`, as the pipeline's processes do.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use shm_types::ImuSample;
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns, use_fine_timer_slack};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::WaitMode;
use shmfusion_runtime::{
    bench, wait_mode, Bus, Inbox, Publisher, Schedule, Shutdown, Subscriber, WaitParts,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Role {
    Publish,
    Subscribe,
}

#[derive(Debug, Parser)]
#[command(about = "Synthetic publishers and subscribers for the scale series of `shmfusion bench`")]
struct Args {
    #[arg(long, value_enum)]
    role: Role,
    #[arg(long)]
    prefix: String,
    /// Name of this process (its node and its figures file).
    #[arg(long)]
    name: String,
    /// Number of synthetic sensor channels.
    #[arg(long)]
    publishers: usize,
    /// Readers every channel waits for before publishing starts (publish side).
    #[arg(long, default_value_t = 1)]
    subscribers: usize,
    /// Samples per second of each channel (publish side).
    #[arg(long, default_value_t = 200.0)]
    rate: f64,
    /// Seconds of publishing (publish side).
    #[arg(long, default_value_t = 2.0)]
    duration: f64,
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    wait_mode: WaitMode,
    #[arg(long, value_name = "DIR")]
    bench_out: Option<std::path::PathBuf>,
}

/// How long the publishers wait for their readers. Opening a service reads and syncs several
/// files, so 16 readers × 16 channels take seconds to connect on a busy machine.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(90);

fn main() -> ExitCode {
    shmfusion_process::context::init_logging();
    let args = match shmfusion_process::context::parse_args::<Args>() {
        Ok(args) => args,
        Err(code) => return code,
    };
    use shmfusion_config::limits::{is_duration, is_rate};
    let valid = args.publishers > 0 && is_rate(args.rate) && is_duration(args.duration);
    if !valid {
        eprintln!(
            "--publishers, --rate and --duration must be positive (rate and duration within \
             shmfusion_config::limits)"
        );
        return ExitCode::from(shmfusion_process::context::EXIT_CONFIG);
    }
    wait_mode::set(args.wait_mode);
    if let Some(dir) = &args.bench_out {
        bench::enable(dir, &args.name);
    }
    use_fine_timer_slack();
    let result = Shutdown::install()
        .map_err(anyhow::Error::from)
        .and_then(|shutdown| {
            let bus = Bus::open(&args.prefix, &args.name)?;
            let result = match args.role {
                Role::Publish => publish(&bus, &shutdown, &args),
                Role::Subscribe => subscribe(&bus, &shutdown, &args),
            };
            bus.close();
            result
        });
    if let Err(e) = bench::write() {
        tracing::error!("{e:#}");
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("scale: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn channel_owner(index: usize) -> String {
    format!("scale-{index}")
}

fn publish(bus: &Bus, shutdown: &Shutdown, args: &Args) -> anyhow::Result<()> {
    let mut publishers = (0..args.publishers)
        .map(|i| Publisher::<ImuSample>::create_for(bus, &channel_owner(i)))
        .collect::<Result<Vec<_>, _>>()?;
    // The services exist now: readers may open them (`shmfusion bench` waits for this line, so
    // that readers never race the publisher to create a service).
    println!("ready");
    std::io::Write::flush(&mut std::io::stdout())?;
    let give_up = monotonic_ns() + CONNECT_TIMEOUT.as_nanos() as u64;
    while publishers
        .iter()
        .any(|p| p.subscriber_count() < args.subscribers)
    {
        if monotonic_ns() > give_up || shutdown.requested() {
            anyhow::bail!(
                "the {} readers did not subscribe within {CONNECT_TIMEOUT:?}",
                args.subscribers
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // One schedule at N × rate, publishers in turn: each channel at `rate`, evenly staggered.
    let start = monotonic_ns();
    let stop = start + (args.duration * 1e9) as u64;
    let mut schedule = Schedule::new(start, args.rate * args.publishers as f64);
    while !shutdown.requested() {
        match schedule.due(monotonic_ns()) {
            Due::Tick { tick, deadline_ns } => {
                if deadline_ns >= stop {
                    break;
                }
                let mut sample = ImuSample::default();
                sample.header.sample_ns = monotonic_ns();
                publishers[tick as usize % args.publishers].publish(sample)?;
            }
            Due::Wait { deadline_ns } => {
                sleep_until_ns(deadline_ns);
            }
        }
    }
    let published: u64 = publishers.iter().map(|p| p.next_seq()).sum();
    bench::value("published", published.into());
    bench::value("ticks_skipped", schedule.ticks_skipped().into());
    Ok(())
}

fn subscribe(bus: &Bus, shutdown: &Shutdown, args: &Args) -> anyhow::Result<()> {
    let mut subscribers = Vec::with_capacity(args.publishers);
    for i in 0..args.publishers {
        // Connecting takes a while; a stop request meanwhile is honoured at once.
        if shutdown.requested() {
            return Ok(());
        }
        subscribers.push(Subscriber::<ImuSample>::create(bus, &channel_owner(i))?);
    }
    let wait_parts = WaitParts::new()?;
    let inbox = Inbox::new(&wait_parts, shutdown)?;
    let guards = subscribers
        .iter()
        .map(|s| s.watch_in(&inbox))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut received = 0usize;
    loop {
        // Waiting is bounded so that a missed wake-up can never hang the reader.
        let wake = inbox.wait_until(monotonic_ns() + 100_000_000)?;
        for (s, guard) in subscribers.iter().zip(&guards) {
            received += s.drain_woken(&inbox, guard, |_| {})?;
        }
        if wake == shmfusion_runtime::inbox::Wake::Shutdown {
            break;
        }
    }
    bench::value("received", received.into());
    Ok(())
}

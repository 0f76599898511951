//! `shmfusion-pingpong`: the raw iceoryx2 baseline of `shmfusion bench`.
//!
//! Two processes exchange a payload of the IMU sample's size over plain iceoryx2 publish-subscribe
//! services, with none of shmfusion's runtime in between: `--role pong` answers every ping,
//! `--role ping` sends one at `--rate` for `--duration` seconds. Each side stamps
//! `CLOCK_MONOTONIC` just before sending and just after receiving (same machine, same clock).
//! The baseline hop is the ping → pong direction: its receiver has slept since the last ping, as
//! a pipeline subscriber sleeps between samples. The answer finds the ping side just gone to
//! wait, still warm, which is faster than anything a pipeline sees; it is kept apart
//! (`hop_reply`) rather than flattering the baseline. In event mode the receiver sleeps in a WaitSet and
//! is woken by an iceoryx2 event, as shmfusion's inbox is; in spin mode it busy-polls the
//! subscriber. The ping side writes its hop histogram through the same `--bench-out` mechanism
//! as every shmfusion process.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use shm_types::ImuSample;
use shmfusion_runtime::bench::Series;
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns, use_fine_timer_slack};
use shmfusion_runtime::{bench, Shutdown, WaitMode};

/// The payload: the IMU sample's size, with the stamps in front.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("shmfusion/bench/Ping")]
struct Ping {
    seq: u64,
    /// Sender's clock just before sending.
    sent_ns: u64,
    /// For a pong: when the ping it answers was received.
    echoed_ping_received_ns: u64,
    padding: [u8; PADDING],
}

const PADDING: usize = core::mem::size_of::<ImuSample>() - 24;
const _: () = assert!(core::mem::size_of::<Ping>() == core::mem::size_of::<ImuSample>());

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Role {
    Ping,
    Pong,
}

#[derive(Debug, Parser)]
#[command(about = "Raw iceoryx2 ping-pong: the transport baseline of `shmfusion bench`")]
struct Args {
    #[arg(long, value_enum)]
    role: Role,
    /// Service prefix (its own iceoryx2 domain, as for a pipeline).
    #[arg(long)]
    prefix: String,
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    mode: WaitMode,
    /// Pings per second (ping side).
    #[arg(long, default_value_t = 200.0)]
    rate: f64,
    /// Seconds of pinging (ping side).
    #[arg(long, default_value_t = 2.0)]
    duration: f64,
    /// Where the ping side writes its hop histogram (`DIR/{name}.json`).
    #[arg(long, value_name = "DIR")]
    bench_out: Option<std::path::PathBuf>,
    /// Name of this process and of its figures file.
    #[arg(long, default_value = "pingpong")]
    name: String,
}

/// How long the ping side waits for its partner to appear, and for one answer.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);
const ANSWER_TIMEOUT: Duration = Duration::from_millis(500);

fn main() -> ExitCode {
    shmfusion_process::context::init_logging();
    let args = match shmfusion_process::context::parse_args::<Args>() {
        Ok(args) => args,
        Err(code) => return code,
    };
    use shmfusion_config::limits::{is_duration, is_rate};
    if !(is_rate(args.rate) && is_duration(args.duration)) {
        eprintln!("--rate and --duration must be positive numbers within shmfusion_config::limits");
        return ExitCode::from(shmfusion_process::context::EXIT_CONFIG);
    }
    if let Some(dir) = &args.bench_out {
        bench::enable(dir, &args.name);
    }
    use_fine_timer_slack();
    let result = run(&args);
    // The node is gone; the last one of the domain also takes its management segment along.
    if let Ok(config) = shmfusion_runtime::bus::iceoryx_config(&args.prefix) {
        shmfusion_runtime::bus::remove_unused_domain_segment(&config);
    }
    if let Err(e) = bench::write() {
        tracing::error!("{e:#}");
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("pingpong: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// One direction: the services, and this side's ports on them.
struct Link {
    publisher: Publisher<ipc::Service, Ping, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, Ping, ()>,
    listener: Listener<ipc::Service>,
}

fn run(args: &Args) -> anyhow::Result<()> {
    let shutdown = Shutdown::install()?;
    let config = shmfusion_runtime::bus::iceoryx_config(&args.prefix)?;
    let node = NodeBuilder::new()
        .name(&NodeName::new(&args.name).map_err(|e| anyhow::anyhow!("{e:?}"))?)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("cannot create the node: {e:?}"))?;
    let (send_name, receive_name) = match args.role {
        Role::Ping => ("ping", "pong"),
        Role::Pong => ("pong", "ping"),
    };
    let open = |name: &str| -> anyhow::Result<_> {
        let name = ServiceName::new(&format!("{}/bench/{name}", args.prefix))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let samples = node
            .service_builder(&name)
            .publish_subscribe::<Ping>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(shmfusion_runtime::bus::SUBSCRIBER_BUFFER)
            .open_or_create()
            .map_err(|e| anyhow::anyhow!("cannot open `{name}`: {e:?}"))?;
        let events = node
            .service_builder(&name)
            .event()
            .open_or_create()
            .map_err(|e| anyhow::anyhow!("cannot open the events of `{name}`: {e:?}"))?;
        Ok((samples, events))
    };
    let (out_samples, out_events) = open(send_name)?;
    let (in_samples, in_events) = open(receive_name)?;
    let port = |e: &dyn std::fmt::Debug| anyhow::anyhow!("cannot create a port: {e:?}");
    let link = Link {
        publisher: out_samples
            .publisher_builder()
            .create()
            .map_err(|e| port(&e))?,
        notifier: out_events
            .notifier_builder()
            .create()
            .map_err(|e| port(&e))?,
        subscriber: in_samples
            .subscriber_builder()
            .buffer_size(shmfusion_runtime::bus::SUBSCRIBER_BUFFER)
            .create()
            .map_err(|e| port(&e))?,
        listener: in_events
            .listener_builder()
            .create()
            .map_err(|e| port(&e))?,
    };
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("cannot create the WaitSet: {e:?}"))?;
    let _guard = waitset
        .attach_notification(&link.listener)
        .map_err(|e| anyhow::anyhow!("cannot attach the listener: {e:?}"))?;
    let receiver = Receiver {
        link: &link,
        waitset: &waitset,
        mode: args.mode,
        shutdown: &shutdown,
    };
    match args.role {
        Role::Pong => pong(&receiver),
        Role::Ping => {
            // The partner is there when it subscribes to our pings and publishes its answers.
            let connected = || {
                out_samples.dynamic_config().number_of_subscribers() > 0
                    && in_samples.dynamic_config().number_of_publishers() > 0
            };
            let give_up = monotonic_ns() + CONNECT_TIMEOUT.as_nanos() as u64;
            while !connected() {
                if monotonic_ns() > give_up || shutdown.requested() {
                    anyhow::bail!("no pong process appeared within {CONNECT_TIMEOUT:?}");
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            ping(&receiver, args)
        }
    }
}

/// Waiting for the next sample in the chosen mode.
struct Receiver<'a> {
    link: &'a Link,
    waitset: &'a WaitSet<ipc::Service>,
    mode: WaitMode,
    shutdown: &'a Shutdown,
}

impl Receiver<'_> {
    /// The next sample and the time it was taken, or `None` on shutdown or after `timeout`.
    fn next(&self, timeout: Duration) -> anyhow::Result<Option<(Ping, u64)>> {
        let give_up = monotonic_ns() + timeout.as_nanos() as u64;
        loop {
            if let Some(sample) = self
                .link
                .subscriber
                .receive()
                .map_err(|e| anyhow::anyhow!("receive: {e:?}"))?
            {
                return Ok(Some((*sample, monotonic_ns())));
            }
            let now = monotonic_ns();
            if self.shutdown.requested() || now >= give_up {
                return Ok(None);
            }
            match self.mode {
                WaitMode::Spin => core::hint::spin_loop(),
                WaitMode::Event => {
                    self.waitset
                        .wait_and_process_once_with_timeout(
                            |_| CallbackProgression::Continue,
                            Duration::from_nanos(give_up - now),
                        )
                        .map_err(|e| anyhow::anyhow!("WaitSet wait failed: {e:?}"))?;
                    // Consume the wake-ups; the loop then takes the sample.
                    let _ = self.link.listener.try_wait(|_| {});
                }
            }
        }
    }

    /// Sends `ping`, stamped just before it is handed over; returns the stamp.
    fn send(&self, mut ping: Ping) -> anyhow::Result<u64> {
        let sample = self
            .link
            .publisher
            .loan_uninit()
            .map_err(|e| anyhow::anyhow!("loan: {e:?}"))?;
        ping.sent_ns = monotonic_ns();
        sample
            .write_payload(ping)
            .send()
            .map_err(|e| anyhow::anyhow!("send: {e:?}"))?;
        if self.mode == WaitMode::Event {
            self.link
                .notifier
                .notify()
                .map_err(|e| anyhow::anyhow!("notify: {e:?}"))?;
        }
        Ok(ping.sent_ns)
    }
}

fn pong(receiver: &Receiver) -> anyhow::Result<()> {
    while !receiver.shutdown.requested() {
        if let Some((ping, received_ns)) = receiver.next(Duration::from_millis(100))? {
            receiver.send(Ping {
                echoed_ping_received_ns: received_ns,
                ..ping
            })?;
        }
    }
    Ok(())
}

fn ping(receiver: &Receiver, args: &Args) -> anyhow::Result<()> {
    let mut hops = Series::new("hop")
        .label("from", "ping")
        .label("to", "pong")
        .label("mode", args.mode.name());
    let mut replies = Series::new("hop_reply")
        .label("from", "pong")
        .label("to", "ping")
        .label("mode", args.mode.name());
    let period_ns = (1e9 / args.rate) as u64;
    let start = monotonic_ns();
    let count = (args.duration * args.rate).ceil() as u64;
    let mut lost = 0u64;
    for seq in 0..count {
        if receiver.shutdown.requested() {
            break;
        }
        sleep_until_ns(start + seq * period_ns);
        let ping = Ping {
            seq,
            sent_ns: 0,
            echoed_ping_received_ns: 0,
            padding: [0; PADDING],
        };
        let sent_ns = receiver.send(ping)?;
        // Answers to earlier, timed-out pings may still come: skip them.
        loop {
            match receiver.next(ANSWER_TIMEOUT)? {
                Some((answer, received_ns)) if answer.seq == seq => {
                    hops.record(answer.echoed_ping_received_ns.saturating_sub(sent_ns));
                    replies.record(received_ns.saturating_sub(answer.sent_ns));
                    break;
                }
                Some(_) => continue,
                None => {
                    lost += 1;
                    break;
                }
            }
        }
    }
    bench::value("pings", count.into());
    bench::value("lost", lost.into());
    Ok(())
}

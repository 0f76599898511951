//! The health monitor: for every publisher of the pipeline, its measured rate, the age of its
//! newest sample, its sequence gaps, its corrupt samples and whether iceoryx2 lists its node as
//! alive; classified OK / STALE / DEAD / FLOOD.
//!
//! It drains and evaluates every [`DETECTION_PERIOD_NS`] (a kill shows as DEAD within that period of
//! iceoryx2 seeing the node dead), logs every change of state and publishes a health report at
//! once when one happens (so every transition is on the bus and in the MCAP log), besides the
//! regular report and table at the configured rate.

mod liveness;
mod monitor;
mod rate_window;

use std::process::ExitCode;

use shm_types::{HealthReport, ReportTrigger};
use shmfusion_config::channels::published_channels;
use shmfusion_config::Role;
use shmfusion_process::ProcessContext;
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::screen::OrderCheck;
use shmfusion_runtime::{Inbox, Publisher, WaitParts};

use monitor::Monitor;

/// How often publishers are classified. The bound for a kill is max(3 periods, 50 ms); 10 ms
/// keeps the detection well inside it for every channel. iceoryx2's node list is read far less
/// often ([`LISTING_REFRESH_NS`]).
pub const DETECTION_PERIOD_NS: u64 = 10_000_000;

/// Longest time the monitor goes on judging liveness from one node listing while every
/// publisher keeps publishing (a publisher that publishes is alive). A listing parses every
/// node's details file: a few milliseconds of CPU, which on 2 cores delays the drivers; at one
/// listing every 200 ms, 1 % of the 1 kHz pipeline's states were 5 ms old (`shmfusion bench
/// --imu-fusion-rate 1000`: sample-to-estimate p99 5.1 ms, against 0.8 ms at one every 5 s).
/// A publisher that falls behind, or whose node was not alive, gets a fresh listing at the
/// next detection instead, so a kill is still seen within a detection period or two; and one
/// whose sequence starts over was replaced, whatever the listing says (a restart can beat it).
pub const LISTING_REFRESH_NS: u64 = 5_000_000_000;

fn main() -> ExitCode {
    shmfusion_process::run("health", run)
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Health(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a health monitor", context.name());
    };
    let watched: Vec<_> = published_channels(&context.config)
        .into_iter()
        .filter(|c| c.process != context.name())
        .collect();
    let subscribers = watched
        .iter()
        .map(|c| any_subscriber::subscribe(&context.bus, c))
        .collect::<Result<Vec<Box<dyn AnySubscriber>>, _>>()?;
    let mut reports = Publisher::<HealthReport>::create(&context.bus)?;
    let mut monitor = Monitor::new(&watched, settings.stale_after_periods, monotonic_ns());

    // Sample order per publisher, for the screening (kept apart from the monitor so that a
    // drain can borrow both).
    let mut orders = vec![OrderCheck::default(); subscribers.len()];
    let mut restarts_seen = vec![0u64; subscribers.len()];
    // The monitor drains at its detection rate instead of on every sample's wake-up: one queue
    // (512 samples) holds 10 ms of even a 50 kHz flood, and a flood then costs it no more
    // wake-ups than a quiet pipeline.
    let wait_parts = WaitParts::new()?;
    let inbox = Inbox::new(&wait_parts, &context.shutdown)?;
    let report_period_ns = (1e9 / settings.rate_hz) as u64;
    let mut next_report = monotonic_ns() + report_period_ns;
    let mut next_detection = monotonic_ns();
    let mut listing: Option<(u64, Option<_>)> = None;
    context.ready();
    while !context.should_stop() {
        let deadline = context.bounded(next_report).min(next_detection);
        inbox.wait_until(deadline)?;
        for (index, s) in subscribers.iter().enumerate() {
            // An imported channel's header holds another host's clock: its age and rate are
            // judged by when it arrived here (README, "Two machines").
            let imported = s.published().imported_from.is_some();
            s.drain_screened(&mut orders[index], &mut |header, fault| {
                if imported {
                    monitor.saw_at(index, header, fault, monotonic_ns())
                } else {
                    monitor.saw(index, header, fault)
                }
            })?;
            monitor.set_gaps(index, s.gaps());
            if orders[index].restarts() > restarts_seen[index] {
                restarts_seen[index] = orders[index].restarts();
                monitor.restarted(index);
            }
        }
        if monotonic_ns() >= next_detection {
            // A killed publisher falls silent first, so a fresh listing whenever one is behind
            // keeps the kill detection within a detection period or two of its silence.
            let now = monotonic_ns();
            let fresh = match &listing {
                Some((at, Some(_))) => {
                    now.saturating_sub(*at) >= LISTING_REFRESH_NS || monitor.needs_listing(now)
                }
                _ => true,
            };
            if fresh {
                listing = Some((now, liveness::alive_nodes(context.bus.config())));
            }
            let alive = listing.as_ref().and_then(|(_, nodes)| nodes.as_ref());
            let now = monotonic_ns();
            if !monitor.evaluate(now, alive).is_empty() {
                reports.publish(monitor.report(now, ReportTrigger::Transition))?;
            }
            if fresh
                && alive
                    .iter()
                    .flat_map(|nodes| nodes.values())
                    .any(|n| *n == liveness::NodeLiveness::Dead)
            {
                liveness::remove_dead(context.bus.config());
            }
            next_detection = advance(next_detection, monotonic_ns(), DETECTION_PERIOD_NS);
        }
        let now = monotonic_ns();
        if now >= next_report {
            let report = monitor.report(now, ReportTrigger::Periodic);
            print!("{}", monitor::table(&report));
            reports.publish(report)?;
            next_report = advance(next_report, now, report_period_ns);
        }
    }
    Ok(())
}

/// The first deadline of the schedule `deadline + k·period` after `now` (missed ones are
/// skipped, not caught up).
fn advance(mut deadline: u64, now: u64, period: u64) -> u64 {
    while deadline <= now {
        deadline += period;
    }
    deadline
}

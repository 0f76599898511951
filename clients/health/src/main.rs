//! The health monitor: for every publisher of the pipeline, its measured rate, the age of its
//! newest sample, its sequence gaps and whether iceoryx2 lists its node as alive; classified
//! OK / STALE / DEAD / FLOOD, printed as a compact table and published as a health report at the
//! configured rate. Every change of state is logged.

mod liveness;
mod monitor;

use std::process::ExitCode;

use shm_types::HealthReport;
use shmfusion_config::Role;
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::topology::published_channels;
use shmfusion_runtime::{Inbox, ProcessContext, Publisher};

use monitor::Monitor;

fn main() -> ExitCode {
    shmfusion_runtime::run("health", run)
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
    let mut monitor = Monitor::new(&watched, settings.stale_after_periods);

    let inbox = Inbox::new(&context.shutdown)?;
    let _guards = subscribers
        .iter()
        .map(|s| inbox.watch(s.listener()))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let period_ns = (1e9 / settings.rate_hz) as u64;
    let mut next_report = monotonic_ns() + period_ns;
    while !context.should_stop() {
        let deadline = context
            .stop_at_ns
            .map_or(next_report, |s| next_report.min(s));
        inbox.wait_until(deadline)?;
        for (index, s) in subscribers.iter().enumerate() {
            s.drain_headers(&mut |header| monitor.saw(index, header))?;
            monitor.set_gaps(index, s.gaps());
        }
        let now = monotonic_ns();
        if now >= next_report {
            let alive = liveness::alive_nodes(context.bus.config());
            let report = monitor.report(now, alive.as_ref());
            print!("{}", monitor::table(&report));
            reports.publish(report)?;
            while next_report <= now {
                next_report += period_ns;
            }
        }
    }
    Ok(())
}

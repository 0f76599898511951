//! What the fusion daemon measures for `shmfusion bench` (inert without `--bench-out`): how late
//! each tick starts after its absolute deadline, how old the newest IMU sample in each published
//! state is, and whether the loop ran as many ticks as the wall clock says it should have.

use shmfusion_runtime::bench::{self, AgeSeries, Series};
use shmfusion_runtime::Schedule;

pub struct Probe {
    tick_jitter: Series,
    sample_to_estimate: AgeSeries,
    /// From a tick's start to its first state's publication: the daemon's own work on the path.
    tick_to_state: Series,
    tick_started_ns: Option<u64>,
}

impl Probe {
    pub fn new() -> Self {
        Self {
            tick_jitter: Series::new("tick_jitter"),
            sample_to_estimate: AgeSeries::new("sample_to_estimate"),
            tick_to_state: Series::new("tick_to_state"),
            tick_started_ns: None,
        }
    }

    /// A tick due at `deadline_ns` starts at `now_ns`.
    pub fn tick(&mut self, deadline_ns: u64, now_ns: u64) {
        self.tick_jitter.record(now_ns.saturating_sub(deadline_ns));
        self.tick_started_ns = Some(now_ns);
    }

    /// A state whose newest IMU sample was stamped `imu_sample_ns` (if it holds one) was
    /// published at `publish_ns`.
    pub fn published(&mut self, imu_sample_ns: Option<u64>, publish_ns: u64) {
        if let Some(start) = self.tick_started_ns.take() {
            self.tick_to_state.record(publish_ns.saturating_sub(start));
        }
        if let Some(t) = imu_sample_ns {
            self.sample_to_estimate.record(t, publish_ns);
        }
    }

    /// The loop started its schedule at `start_ns` and left it at `stop_ns`: the deadlines in
    /// between are the ticks it should have run. Their difference to the ticks it did run is
    /// its drift (positive: ticks lost).
    pub fn finish(self, schedule: &Schedule, start_ns: u64, stop_ns: u64) {
        let expected = stop_ns.saturating_sub(start_ns) / schedule.period_ns() + 1;
        bench::value("ticks_expected", expected.into());
        bench::value("ticks_run", schedule.ticks_run().into());
        bench::value("ticks_skipped", schedule.ticks_skipped().into());
        bench::value(
            "tick_drift",
            (expected as i64 - schedule.ticks_run() as i64).into(),
        );
        bench::value("period_ns", schedule.period_ns().into());
    }
}

//! The one JSON line the daemon prints at exit, for `shmfusion up`'s run summary and the tests:
//! its ticks, each estimator's outputs, each sensor's samples and what was refused.

use shmfusion_estimators::engine::{Engine, Sensor};
use shmfusion_runtime::clock::seconds_between;

use crate::cadence::Cadence;
use crate::inputs::Inputs;
use crate::EstimatorService;

/// What a run of the daemon did.
pub struct Run<'a> {
    pub process: &'a str,
    pub cadence: &'a Cadence,
    pub start_ns: u64,
    pub stop_ns: u64,
    pub last_tick_ns: u64,
    pub engine: &'a Engine,
    pub outputs: &'a [EstimatorService],
    pub inputs: &'a Inputs,
    pub imu_dropped: u64,
}

impl Run<'_> {
    pub fn json(&self) -> serde_json::Value {
        let engine = self.engine;
        let counts = engine.sample_counts();
        let samples: serde_json::Map<_, _> = Sensor::ALL
            .iter()
            .map(|s| {
                let c = counts[s.index()];
                (
                    s.name().to_string(),
                    serde_json::json!({
                        "accepted": c.accepted, "rejected": c.rejected,
                        "filtered": c.filtered, "late": c.late,
                    }),
                )
            })
            .collect();
        let estimators: Vec<_> = self
            .outputs
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let c = engine.estimator_counts(i).unwrap_or_default();
                serde_json::json!({
                    "estimator": o.name.as_str(),
                    "service": o.publisher.service(),
                    "published": o.publisher.next_seq(),
                    "silent_ticks": c.silent_ticks,
                    "refused": c.refused,
                    "resets": c.resets,
                    "skipped_ticks": c.skipped_ticks,
                    "gap_restarts": c.gap_restarts,
                })
            })
            .collect();
        let schedule = self.cadence.schedule();
        serde_json::json!({
            "process": self.process,
            "ticks_run": schedule.ticks_run(),
            "ticks_skipped": schedule.ticks_skipped(),
            // Wall time from the first deadline to the stop, measured apart from the schedule,
            // so the tick count can be checked against it: a loop that drifts runs fewer ticks
            // than it should.
            "wall_s": seconds_between(self.start_ns, self.stop_ns),
            "last_deadline_s": seconds_between(self.start_ns, self.last_tick_ns),
            "rate_hz": self.cadence.rate_hz(),
            "following_imu": self.cadence.following_imu(),
            "published": self.outputs.iter().map(|o| o.publisher.next_seq()).sum::<u64>(),
            "estimators": estimators,
            "samples": samples,
            "imu_dropped": self.imu_dropped,
            "imu_refused": counts[Sensor::Imu.index()].rejected,
            "refused_inputs": self.inputs.refusals_json(),
            "received_inputs": self.inputs.reception_json(),
        })
    }
}

//! The engine: every configured estimator side by side over one stream of samples, each at its
//! own fixed rate in sample time.
//!
//! Samples are pushed in any order and queued; [`Engine::advance_to`] then walks sample time up
//! to a given instant, merging the queued samples with the estimators' ticks (tick `k` of an
//! estimator of rate r is at `origin + k/r`). Samples at a tick's time are taken before it. So
//! the output depends only on the samples and the instants they are advanced to, never on the
//! wall clock: replaying a file gives the same rows every time, and the daemon gives what a
//! replay of its inputs would.

use super::adapters;
use super::checks::InputLimits;
use super::conditioning::Calibration;
use super::estimate::Estimate;
use super::estimator::{Estimator, EstimatorSpec, Handled};
use super::prefilter::{ChannelFilters, Filtered, PrefilterSettings};
use super::sample::{Sample, Sensor};
use shm_types::rules::Freshness;

use super::status::{SampleCounts, SensorFlags, Status};

/// Everything the engine is built from.
#[derive(Debug, Clone, Default)]
pub struct EngineSettings {
    pub estimators: Vec<EstimatorSpec>,
    pub limits: InputLimits,
    pub calibration: Calibration,
    pub prefilters: PrefilterSettings,
    /// Per sensor ([`Sensor::index`]): how long it may stay silent before it is flagged stale,
    /// s; `None` for a sensor that is not expected.
    pub stale_after_s: [Option<f64>; Sensor::COUNT],
}

/// A setting the engine cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    #[error("estimator `{name}`: rate {rate_hz} Hz must be positive and finite")]
    BadRate { name: String, rate_hz: f64 },
    #[error("estimator name `{0}` is used twice")]
    DuplicateName(String),
}

/// One estimator's output at one of its ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Index of the estimator in [`EngineSettings::estimators`].
    pub estimator: usize,
    /// The estimator's tick number, from 0 at the engine's origin.
    pub tick: u64,
    pub estimate: Estimate,
    pub status: Status,
}

/// What happened to one estimator's ticks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EstimatorCounts {
    pub outputs: u64,
    /// Ticks without an estimate (before the estimator could start).
    pub silent_ticks: u64,
    /// Samples the estimator refused.
    pub refused: u64,
    /// Resets after a non-finite state.
    pub resets: u64,
    /// Ticks passed over without an output ([`Engine::skip_ticks_through`]): the daemon was
    /// held up, and a state for those instants would have been published too late to use.
    pub skipped_ticks: u64,
    /// Fresh starts after an IMU gap longer than the estimator bridges
    /// ([`Estimator::max_imu_gap_s`]).
    pub gap_restarts: u64,
}

struct Slot {
    spec: EstimatorSpec,
    estimator: Box<dyn Estimator>,
    period_s: f64,
    next_tick: u64,
    used: [bool; Sensor::COUNT],
    /// Each sensor's rejection count at this estimator's previous output.
    rejected_seen: [u64; Sensor::COUNT],
    reset_pending: bool,
    restart_pending: bool,
    counts: EstimatorCounts,
}

impl Slot {
    fn tick_time(&self, origin_s: f64) -> f64 {
        origin_s + self.next_tick as f64 * self.period_s
    }
}

pub struct Engine {
    slots: Vec<Slot>,
    limits: InputLimits,
    calibration: Calibration,
    filters: ChannelFilters,
    sensors: [Freshness; Sensor::COUNT],
    counts: [SampleCounts; Sensor::COUNT],
    /// Waiting samples, in time order (equal times in push order).
    queue: std::collections::VecDeque<Sample>,
    origin_s: Option<f64>,
    /// Sample time already processed; older samples are late.
    processed_to_s: f64,
    /// Time of the newest IMU sample handed to the estimators.
    newest_imu_s: Option<f64>,
}

impl Engine {
    pub fn new(settings: &EngineSettings) -> Result<Self, EngineError> {
        let mut slots = Vec::with_capacity(settings.estimators.len());
        for spec in &settings.estimators {
            if !(spec.rate_hz.is_finite() && spec.rate_hz > 0.0) {
                return Err(EngineError::BadRate {
                    name: spec.name.clone(),
                    rate_hz: spec.rate_hz,
                });
            }
            if slots.iter().any(|s: &Slot| s.spec.name == spec.name) {
                return Err(EngineError::DuplicateName(spec.name.clone()));
            }
            slots.push(Slot {
                estimator: adapters::build(&spec.method),
                spec: spec.clone(),
                period_s: 1.0 / spec.rate_hz,
                next_tick: 0,
                used: [false; Sensor::COUNT],
                rejected_seen: [0; Sensor::COUNT],
                reset_pending: false,
                restart_pending: false,
                counts: EstimatorCounts::default(),
            });
        }
        let mut sensors = [Freshness::default(); Sensor::COUNT];
        for (sensor, limit) in sensors.iter_mut().zip(settings.stale_after_s) {
            *sensor = Freshness::with_limit(limit.map(sample_ns));
        }
        Ok(Self {
            slots,
            limits: settings.limits,
            calibration: settings.calibration.clone(),
            filters: ChannelFilters::new(&settings.prefilters),
            sensors,
            counts: [SampleCounts::default(); Sensor::COUNT],
            queue: Default::default(),
            origin_s: None,
            processed_to_s: f64::NEG_INFINITY,
            newest_imu_s: None,
        })
    }

    /// Sets tick 0 of every estimator at `t_s` (the daemon's start). Without it, the first
    /// sample's time is the origin. Only the first call counts.
    pub fn start(&mut self, t_s: f64) {
        if self.origin_s.is_none() && t_s.is_finite() {
            self.origin_s = Some(t_s);
        }
    }

    /// Moves tick 0 of every estimator (and so every tick not yet run) by `delta_s`: the daemon
    /// follows the phase of its IMU ([`shmfusion_runtime::phase_lock`]'s caller). Tick numbers
    /// are kept.
    pub fn shift_origin(&mut self, delta_s: f64) {
        if let Some(origin) = &mut self.origin_s {
            if delta_s.is_finite() {
                *origin += delta_s;
            }
        }
    }

    /// Passes over every estimator tick at or before `t_s` that has not run, without an
    /// output, counting them ([`EstimatorCounts::skipped_ticks`]). The samples before them are
    /// still taken in order by the next [`Self::advance_to`]; only the outputs are dropped.
    pub fn skip_ticks_through(&mut self, t_s: f64) {
        let Some(origin) = self.origin_s else {
            return;
        };
        for slot in &mut self.slots {
            let first_after = ((t_s - origin) / slot.period_s).floor() + 1.0;
            if first_after.is_finite() && first_after > slot.next_tick as f64 {
                let to = first_after as u64;
                slot.counts.skipped_ticks += to - slot.next_tick;
                slot.next_tick = to;
            }
        }
    }

    /// The estimators' specs, in output-index order.
    pub fn estimators(&self) -> impl Iterator<Item = &EstimatorSpec> {
        self.slots.iter().map(|s| &s.spec)
    }

    /// What happened to each sensor's samples so far, by [`Sensor::index`].
    pub fn sample_counts(&self) -> &[SampleCounts; Sensor::COUNT] {
        &self.counts
    }

    /// What happened to estimator `index`'s ticks so far.
    pub fn estimator_counts(&self, index: usize) -> Option<EstimatorCounts> {
        self.slots.get(index).map(|s| s.counts)
    }

    /// Queues `sample` for the next [`Self::advance_to`]. A sample older than what was already
    /// processed is dropped and counted late; one without a finite time is rejected.
    pub fn push(&mut self, sample: Sample) {
        let t = sample.t_s();
        let counts = &mut self.counts[sample.sensor().index()];
        if !t.is_finite() {
            counts.rejected += 1;
            self.sensors[sample.sensor().index()].refused();
            return;
        }
        if t < self.processed_to_s {
            counts.late += 1;
            return;
        }
        self.start(t);
        let at = self.queue.partition_point(|s| s.t_s() <= t);
        self.queue.insert(at, sample);
    }

    /// Processes every queued sample and tick up to `t_s` in time order, appending the
    /// estimators' outputs to `out`.
    pub fn advance_to(&mut self, t_s: f64, out: &mut Vec<Output>) {
        let Some(origin) = self.origin_s else {
            return;
        };
        loop {
            let sample_t = self.queue.front().map(Sample::t_s).filter(|&s| s <= t_s);
            let tick = self
                .slots
                .iter()
                .enumerate()
                .map(|(i, slot)| (i, slot.tick_time(origin)))
                .filter(|&(_, tt)| tt <= t_s)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match (sample_t, tick) {
                (Some(st), Some((_, tt))) if st <= tt => self.process_next_sample(),
                (Some(_), None) => self.process_next_sample(),
                (_, Some((index, tt))) => self.run_tick(index, tt, out),
                (None, None) => break,
            }
        }
        self.processed_to_s = self.processed_to_s.max(t_s);
    }

    fn process_next_sample(&mut self) {
        let Some(sample) = self.queue.pop_front() else {
            return;
        };
        let sensor = sample.sensor().index();
        if !self.limits.accepts(&sample) {
            self.counts[sensor].rejected += 1;
            self.sensors[sensor].refused();
            return;
        }
        let calibrated = self.calibration.apply(&sample);
        let filtered = match self.filters.apply(&calibrated) {
            Filtered::Refused => {
                self.counts[sensor].filtered += 1;
                self.sensors[sensor].refused();
                return;
            }
            // The filter's estimate stands in for a faulty value (§5.2): used, but flagged.
            Filtered::Replaced(filtered) => {
                self.counts[sensor].filtered += 1;
                self.sensors[sensor].replaced(sample_ns(sample.t_s()));
                filtered
            }
            Filtered::Passed(filtered) => {
                self.counts[sensor].accepted += 1;
                self.sensors[sensor].accepted(sample_ns(sample.t_s()));
                filtered
            }
        };
        if let Sample::Imu(imu) = &filtered {
            let gap = self.newest_imu_s.map(|t| imu.t_s - t);
            self.newest_imu_s = Some(imu.t_s);
            for slot in &mut self.slots {
                if gap.is_some_and(|g| g > slot.estimator.max_imu_gap_s()) {
                    slot.estimator = adapters::build(&slot.spec.method);
                    slot.restart_pending = true;
                    slot.counts.gap_restarts += 1;
                }
            }
        }
        for slot in &mut self.slots {
            match slot.estimator.handle(&filtered) {
                Handled::Used => slot.used[sensor] = true,
                Handled::Ignored => {}
                Handled::Refused => slot.counts.refused += 1,
            }
        }
    }

    fn run_tick(&mut self, index: usize, t_s: f64, out: &mut Vec<Output>) {
        let sensors = self.sensors;
        let rejections = self.counts.map(|c| c.rejected + c.filtered);
        let slot = &mut self.slots[index];
        let tick = slot.next_tick;
        slot.next_tick += 1;
        let Some(estimate) = slot.estimator.estimate(t_s) else {
            slot.counts.silent_ticks += 1;
            return;
        };
        if !estimate.is_finite() {
            // Never publish a non-finite state: start the estimator afresh and say so in its
            // next output.
            slot.estimator = adapters::build(&slot.spec.method);
            slot.reset_pending = true;
            slot.counts.resets += 1;
            slot.counts.silent_ticks += 1;
            return;
        }
        let mut status = Status {
            diverged_reset: estimate.diverged_reset || slot.reset_pending,
            restarted: slot.restart_pending,
            ..Default::default()
        };
        for sensor in Sensor::ALL {
            let i = sensor.index();
            status.sensors[i] = SensorFlags {
                used: slot.used[i],
                stale: sensors[i].is_stale(sample_ns(t_s)),
                rejected: sensors[i].flagged || rejections[i] != slot.rejected_seen[i],
            };
        }
        if estimate.diverged_reset {
            slot.counts.resets += 1;
        }
        slot.used = [false; Sensor::COUNT];
        slot.rejected_seen = rejections;
        slot.reset_pending = false;
        slot.restart_pending = false;
        slot.counts.outputs += 1;
        out.push(Output {
            estimator: index,
            tick,
            estimate,
            status,
        });
    }
}

/// A sample time in the engine's seconds as the nanoseconds the freshness rule counts in
/// (times before 0 count as 0: the engine's clock starts at its first sample).
fn sample_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

//! When the daemon's loop ticks: at its rate on absolute deadlines, placed just after the IMU's
//! samples; or, with a polling program, in step with the program's cycle.
//!
//! **Following the IMU.** A tick that falls at a random point of the IMU's period takes its
//! newest sample on average half a period old (2.5 ms at 200 Hz). So the loop learns the IMU's
//! phase from its sample times ([`PhaseLock`]) and moves its deadlines to just after them
//! (a high quantile of the stamps plus a guard), following it when it drifts or jumps (a
//! restarted driver). A tick whose deadline has passed waits a little longer, up to
//! [`ImuFollow::wait_ns`], for an IMU sample of its period that is stamped but not yet
//! delivered; the daemon's WaitSet wakes it the moment the sample arrives. Ticks keep their
//! fixed rate and absolute deadlines; only the phase moves, and the engine's estimator ticks
//! move with it. This holds when the IMU's rate is a whole multiple of the loop's or the
//! other way round (else the ticks cannot all follow samples); without an IMU, or with an
//! irregular one, the loop keeps the phase it started with.
//!
//! **With a polling program** the loop runs a whole number of ticks per cycle (or one every few
//! cycles), never fewer than `rate_hz` asks for ([`PollingSettings::loop_ticks`]), so every
//! cycle sees the same ticks at the same places among the slots: a tick takes the same sensors
//! fresh each time instead of drifting through the program. The ticks sit half a slot after
//! cycle starts (and their even divisions): a sample polled at a slot instant has half a slot
//! to reach the bus before a tick falls due. The program fixes the phase; nothing is learned.
//!
//! **After a stall** (the daemon stopped or starved) only the newest due tick runs: the ticks
//! it overtook are skipped and counted ([`Schedule::without_catch_up`]), never published late.
//!
//! [`PollingSettings::loop_ticks`]: shmfusion_config::PollingSettings::loop_ticks

use shmfusion_config::{Config, FusionSettings, SensorKind};
use shmfusion_runtime::phase_lock::{PhaseLock, PhaseLockSettings};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::Schedule;

/// What the loop does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Sleep (woken early by news) until `until_ns`.
    Wait { until_ns: u64 },
    /// Run the tick due at `deadline_ns`.
    Tick { deadline_ns: u64 },
}

/// The loop's ticks.
pub struct Cadence {
    schedule: Schedule,
    imu: Option<ImuFollow>,
}

/// Following the phase of the IMU.
struct ImuFollow {
    lock: PhaseLock,
    /// Whether the lock held at the last [`Cadence::follow`].
    locked: bool,
    newest_ns: Option<u64>,
    /// How long past its deadline a tick waits for its IMU sample.
    wait_ns: u64,
    /// Phase corrections smaller than this are not made, ns (the lock's own noise).
    hysteresis_ns: u64,
    /// The lock's reference, low-pass filtered over the ticks ([`TARGET_SMOOTHING`]); `None`
    /// until it first holds.
    target_ns: Option<u64>,
}

/// Weight of each tick's reference in the filtered target: the reference is a quantile of the
/// publisher's wake-up times and wanders with the machine's load, tick to tick; the target
/// follows it over some fifty ticks, and a stream that really moved within a second.
const TARGET_SMOOTHING: f64 = 0.02;

/// `a − b` modulo `period`, in (−period/2, period/2].
fn wrapped(a: u64, b: u64, period: u64) -> i64 {
    let p = period as i128;
    let mut d = (a as i128 - b as i128).rem_euclid(p);
    if d > p / 2 {
        d -= p;
    }
    d as i64
}

impl ImuFollow {
    /// Whether the IMU is delivering (a sample within three of its periods of `deadline_ns`).
    fn expected(&self, deadline_ns: u64) -> bool {
        self.newest_ns
            .is_some_and(|n| n + 3 * self.lock.period_ns() >= deadline_ns)
    }

    /// Whether the IMU sample of the period ending at `deadline_ns` is in.
    fn arrived(&self, deadline_ns: u64) -> bool {
        self.newest_ns
            .is_some_and(|n| n + self.lock.period_ns() > deadline_ns)
    }
}

impl Cadence {
    /// The loop of `fusion` starting at `now_ns` on a pipeline whose epoch (the start of the
    /// polling program's cycle 0) is `epoch_ns`.
    pub fn new(config: &Config, fusion: &FusionSettings, epoch_ns: u64, now_ns: u64) -> Self {
        let Some(polling) = &config.polling else {
            let schedule = Schedule::new(now_ns, fusion.rate_hz).without_catch_up();
            let imu = config
                .sensors()
                .find(|(_, s)| s.kind == SensorKind::Imu)
                .and_then(|(_, imu)| follow_imu(imu.rate_hz, &schedule));
            return Self { schedule, imu };
        };
        let (cycle_ns, offsets_ns) = polling.loop_ticks(fusion.rate_hz);
        let start = Schedule::cycle_start_after(epoch_ns, polling.cycle_ns(), now_ns)
            + polling.slot_ns() / 2;
        Self {
            schedule: Schedule::phased(start, cycle_ns, offsets_ns).without_catch_up(),
            imu: None,
        }
    }

    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The loop's mean rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        1e9 / self.schedule.period_ns() as f64
    }

    /// Whether the ticks follow the IMU's phase now.
    pub fn following_imu(&self) -> bool {
        self.imu.as_ref().is_some_and(|f| f.locked)
    }

    /// An IMU sample stamped `sample_ns` was received.
    pub fn saw_imu(&mut self, sample_ns: u64) {
        if let Some(follow) = &mut self.imu {
            follow.lock.saw(sample_ns);
            follow.newest_ns = Some(follow.newest_ns.map_or(sample_ns, |n| n.max(sample_ns)));
        }
    }

    /// What to do at `now_ns`. A returned tick is consumed.
    pub fn step(&mut self, now_ns: u64) -> Step {
        let deadline = self.schedule.next_deadline();
        if now_ns < deadline {
            return Step::Wait { until_ns: deadline };
        }
        if let Some(f) = self.imu.as_ref().filter(|f| f.locked) {
            if f.expected(deadline) && !f.arrived(deadline) && now_ns < deadline + f.wait_ns {
                return Step::Wait {
                    until_ns: deadline + f.wait_ns,
                };
            }
        }
        match self.schedule.due(now_ns) {
            Due::Tick { deadline_ns, .. } => Step::Tick { deadline_ns },
            Due::Wait { deadline_ns } => Step::Wait {
                until_ns: deadline_ns,
            },
        }
    }

    /// After a tick: moves the next ticks onto the IMU's phase when it has moved more than the
    /// lock's noise, and returns the move (ns; the engine's ticks must follow it).
    pub fn follow(&mut self) -> Option<i64> {
        let follow = self.imu.as_mut()?;
        let reference = follow.lock.reference_ns();
        let was_locked = follow.locked;
        follow.locked = reference.is_some();
        if follow.locked != was_locked {
            tracing::info!(
                locked = follow.locked,
                "{}",
                if follow.locked {
                    "ticking in phase with the IMU"
                } else {
                    "the IMU's phase is lost (irregular or silent): keeping the loop's own phase"
                }
            );
        }
        let period = self.schedule.period_ns();
        let Some(reference) = reference else {
            follow.target_ns = None;
            return None;
        };
        let target = match follow.target_ns {
            // Newly locked: straight onto the stream.
            None => reference,
            Some(t) => {
                let step = TARGET_SMOOTHING * wrapped(reference, t, period) as f64;
                (t as i64 + step.round() as i64).max(0) as u64
            }
        };
        follow.target_ns = Some(target);
        let delta = wrapped(target, self.schedule.next_deadline(), period);
        // Ticks a little after the target stay put (the lock's noise); ticks before it move at
        // once: the target is only a guard after the samples, and a tick that falls before its
        // period's sample takes the previous one, a whole period old.
        if delta == 0 || (delta < 0 && delta.unsigned_abs() <= follow.hysteresis_ns) {
            return None;
        }
        self.schedule.shift(delta);
        tracing::debug!(
            delta_us = delta as f64 * 1e-3,
            "ticks moved onto the IMU's phase"
        );
        Some(delta)
    }
}

/// Following an IMU of `imu_rate_hz` from a loop on `schedule`: possible when one rate is a
/// whole multiple of the other.
fn follow_imu(imu_rate_hz: f64, schedule: &Schedule) -> Option<ImuFollow> {
    let loop_rate_hz = 1e9 / schedule.period_ns() as f64;
    let whole = |r: f64| r >= 1.0 && (r - r.round()).abs() < 1e-6 * r;
    if !(whole(imu_rate_hz / loop_rate_hz) || whole(loop_rate_hz / imu_rate_hz)) {
        tracing::info!(
            imu_rate_hz,
            loop_rate_hz,
            "the IMU's rate is no whole multiple of the loop's (nor the other way): ticks keep their own phase"
        );
        return None;
    }
    let imu_period_ns = (1e9 / imu_rate_hz).round() as u64;
    let loop_period_ns = schedule.period_ns();
    Some(ImuFollow {
        lock: PhaseLock::new(imu_period_ns, PhaseLockSettings::default()),
        locked: false,
        newest_ns: None,
        // A quarter of the shorter period: a sample later than that is an outlier, which the
        // next tick takes, rather than a reason to hold every state back.
        wait_ns: imu_period_ns.min(loop_period_ns) / 4,
        // The lock's reference wanders with the publisher's wake-up jitter; moving the ticks
        // for less than this would put them off the grid for nothing.
        hysteresis_ns: (loop_period_ns / 50).max(20_000),
        target_ns: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_config::Role;

    fn fusion(config: &Config) -> FusionSettings {
        config
            .processes
            .iter()
            .find_map(|p| match &p.role {
                Role::Fusion(f) => Some(f.clone()),
                _ => None,
            })
            .unwrap()
    }

    #[test]
    fn with_a_program_the_ticks_sit_between_the_slots_of_every_cycle() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/examples/polling-program.toml"
        );
        let config = Config::load(Some(std::path::Path::new(path))).unwrap();
        let settings = fusion(&config);
        let epoch = 5_000_000_000;
        let c = Cadence::new(&config, &settings, epoch, epoch + 12_000_000);
        // 10 ms cycle of 2.5 ms slots; 200 Hz is two ticks a cycle, from the cycle at 20 ms.
        let ticks: Vec<u64> = (0..4)
            .map(|k| c.schedule().deadline_of(k) - epoch)
            .collect();
        assert_eq!(ticks, [21_250_000, 26_250_000, 31_250_000, 36_250_000]);
        assert_eq!(c.rate_hz(), 200.0);
        assert!(c.imu.is_none(), "the program fixes the phase");
    }

    /// The default pipeline's loop fed a 200 Hz IMU stamped at `phase` (+ up to 30 µs).
    fn fed(phase_ns: u64, samples: u64) -> (Cadence, u64) {
        let config = Config::load(None).unwrap();
        let start = 1_000_000_000;
        let mut c = Cadence::new(&config, &fusion(&config), start, start);
        let mut now = start;
        for i in 0..samples {
            let stamp = start + i * 5_000_000 + phase_ns + (i * 7919 % 30_000);
            // Deliver every sample, and run every tick that falls due, in time order.
            loop {
                match c.step(now) {
                    Step::Tick { .. } => {
                        c.follow();
                    }
                    Step::Wait { until_ns } if until_ns <= stamp => now = until_ns,
                    Step::Wait { .. } => break,
                }
            }
            now = stamp + 60_000; // the hop
            c.saw_imu(stamp);
        }
        (c, now)
    }

    #[test]
    fn the_loop_locks_onto_the_imu_and_ticks_just_after_its_samples() {
        let (mut c, now) = fed(3_300_000, 100);
        assert!(c.following_imu());
        // The last sample's tick runs as soon as the sample is in.
        assert!(matches!(c.step(now), Step::Tick { .. }));
        let next = c.schedule().next_deadline();
        let into_period = (next - 1_000_000_000) % 5_000_000;
        // After the stamps (3.3 ms + up to 30 µs) by at most the guard and the hysteresis.
        assert!(
            (3_330_000..=3_330_000 + 20_000 + 50_000).contains(&into_period),
            "{into_period}"
        );
        // Due but the period's sample is not in: wait for it, at most a quarter period.
        assert!(next > now);
        assert_eq!(
            c.step(next),
            Step::Wait {
                until_ns: next + 1_250_000
            }
        );
        c.saw_imu(next - 10_000);
        assert_eq!(c.step(next + 70_000), Step::Tick { deadline_ns: next });
    }

    /// An IMU whose clock runs slow against the daemon's (its stamps move later by `drift_ns`
    /// a sample): every tick, once locked, still falls after its period's sample, never just
    /// before it (which would take the previous sample, a whole period old).
    #[test]
    fn ticks_follow_a_drifting_imu_without_falling_before_its_samples() {
        let config = Config::load(None).unwrap();
        let start = 1_000_000_000u64;
        let period = 5_000_000u64;
        let drift_ns = 300u64;
        let stamp = |i: u64| start + i * period + 1_000_000 + i * drift_ns;
        let mut c = Cadence::new(&config, &fusion(&config), start, start);
        let mut now = start;
        let mut late_ticks = Vec::new();
        for i in 0..3000 {
            loop {
                match c.step(now) {
                    Step::Tick { deadline_ns } => {
                        // The newest stamp at or before the deadline, and how old it is.
                        let k = (0..=i).rev().find(|&k| stamp(k) <= deadline_ns);
                        if let (true, Some(k)) = (i > 200, k) {
                            if deadline_ns - stamp(k) > period / 4 {
                                late_ticks.push((deadline_ns, deadline_ns - stamp(k)));
                            }
                        }
                        c.follow();
                    }
                    Step::Wait { until_ns } if until_ns <= stamp(i) => now = until_ns,
                    Step::Wait { .. } => break,
                }
            }
            now = stamp(i) + 60_000;
            c.saw_imu(stamp(i));
        }
        assert!(c.following_imu());
        assert!(
            late_ticks.is_empty(),
            "{} ticks fell just before their sample, e.g. {:?}",
            late_ticks.len(),
            &late_ticks[..late_ticks.len().min(3)]
        );
    }

    #[test]
    fn without_an_imu_the_loop_keeps_its_own_phase() {
        let mut config = Config::load(None).unwrap();
        config
            .processes
            .retain(|p| !matches!(&p.role, Role::Sensor(s) if s.kind == SensorKind::Imu));
        let c = Cadence::new(&config, &fusion(&config), 0, 12_000_000);
        assert!(c.imu.is_none());
        assert_eq!(c.schedule().deadline_of(0), 12_000_000);
        assert_eq!(c.schedule().period_ns(), 5_000_000);
    }
}

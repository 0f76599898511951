//! A fixed-rate schedule on absolute deadlines.
//!
//! Tick `k` is due at `start + k·period`, computed from `k` rather than from the previous wake-up,
//! so lateness never accumulates: after 60 s at 200 Hz a loop has run 12 000 ticks. A loop that
//! falls far behind (the process was stopped, the machine stalled) skips the ticks it cannot
//! catch up on instead of running them in a burst, and counts them; a loop whose ticks are only
//! worth their newest ([`Schedule::without_catch_up`], the fusion daemon's) skips every tick
//! that a newer one has overtaken. A loop that follows another stream's phase moves its start
//! ([`Schedule::shift`]) and keeps its tick count.
//!
//! A phased schedule ([`Schedule::phased`]) repeats a cycle with several ticks at given offsets:
//! tick `k` is due at `start + (k / m)·cycle + offset[k mod m]`. That is how a sensor follows a
//! polling program (its polls at the program's slot times), and a fixed rate is the case of one
//! offset, 0, in a cycle of one period. All integer nanoseconds: processes on the same cycle stay
//! in step for as long as they run.

/// A fixed-rate or phased schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    start_ns: u64,
    cycle_ns: u64,
    /// Ascending, each < `cycle_ns`; `[0]` for a fixed rate.
    offsets_ns: Vec<u64>,
    next_tick: u64,
    skipped: u64,
    max_backlog: u64,
}

/// What [`Schedule::due`] says about the current time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Due {
    /// Tick number `tick` is due now (its deadline has passed).
    Tick { tick: u64, deadline_ns: u64 },
    /// Nothing is due before `deadline_ns`.
    Wait { deadline_ns: u64 },
}

impl Schedule {
    /// Ticks `rate_hz` times a second, the first tick at `start_ns`. A backlog of more than
    /// `max(10, rate_hz/10)` ticks (100 ms worth, at least ten) is skipped.
    pub fn new(start_ns: u64, rate_hz: f64) -> Self {
        let period_ns = (1e9 / rate_hz).round().max(1.0) as u64;
        Self::phased(start_ns, period_ns, vec![0])
    }

    /// Ticks at `start_ns + c·cycle_ns + offset` for every cycle c and every offset of
    /// `offsets_ns` (ascending, each below `cycle_ns`; offsets out of order or outside the cycle
    /// are dropped, and none left means one at 0). The same backlog rule as [`Schedule::new`],
    /// at the mean rate.
    pub fn phased(start_ns: u64, cycle_ns: u64, mut offsets_ns: Vec<u64>) -> Self {
        let cycle_ns = cycle_ns.max(1);
        debug_assert!(offsets_ns.windows(2).all(|w| w[0] < w[1]));
        offsets_ns.sort_unstable();
        offsets_ns.dedup();
        offsets_ns.retain(|&o| o < cycle_ns);
        if offsets_ns.is_empty() {
            offsets_ns.push(0);
        }
        let mean_rate_hz = offsets_ns.len() as f64 * 1e9 / cycle_ns as f64;
        Self {
            start_ns,
            cycle_ns,
            offsets_ns,
            next_tick: 0,
            skipped: 0,
            max_backlog: ((mean_rate_hz / 10.0).ceil() as u64).max(10),
        }
    }

    /// Runs only the newest due tick when behind: ticks overtaken by a newer one are skipped
    /// (and counted), never run late one after another. For a loop whose tick publishes a state,
    /// where a state already superseded when it is published is no use to anyone.
    pub fn without_catch_up(mut self) -> Self {
        self.max_backlog = 0;
        self
    }

    /// Moves every tick from the next on by `delta_ns` (less than a period either way, so the
    /// next tick still comes after the last one run). For a loop that follows the phase of
    /// another stream ([`crate::phase_lock`]).
    pub fn shift(&mut self, delta_ns: i64) {
        let bound = self.period_ns() as i64 / 2;
        let delta = delta_ns.clamp(-bound, bound);
        self.start_ns = (self.start_ns as i64 + delta).max(0) as u64;
    }

    /// The deadline of the next tick, without consuming it.
    pub fn next_deadline(&self) -> u64 {
        self.deadline_of(self.next_tick)
    }

    /// The first cycle start at or after `now_ns` of a cycle that started at `epoch_ns`: where a
    /// process that joins a running cycle starts its phased schedule (`epoch_ns` itself while
    /// it is still ahead).
    pub fn cycle_start_after(epoch_ns: u64, cycle_ns: u64, now_ns: u64) -> u64 {
        let cycle_ns = cycle_ns.max(1);
        if now_ns <= epoch_ns {
            return epoch_ns;
        }
        epoch_ns + (now_ns - epoch_ns).div_ceil(cycle_ns) * cycle_ns
    }

    /// The mean interval between ticks (the period of a fixed-rate schedule).
    pub fn period_ns(&self) -> u64 {
        self.cycle_ns / self.offsets_ns.len() as u64
    }

    pub fn start_ns(&self) -> u64 {
        self.start_ns
    }

    /// The absolute deadline of tick `tick`.
    pub fn deadline_of(&self, tick: u64) -> u64 {
        let m = self.offsets_ns.len() as u64;
        self.start_ns + (tick / m) * self.cycle_ns + self.offsets_ns[(tick % m) as usize]
    }

    /// How many ticks are due by `now_ns` (deadline ≤ now).
    fn due_by(&self, now_ns: u64) -> u64 {
        let Some(elapsed) = now_ns.checked_sub(self.start_ns) else {
            return 0;
        };
        let m = self.offsets_ns.len() as u64;
        let into_cycle = elapsed % self.cycle_ns;
        (elapsed / self.cycle_ns) * m + self.offsets_ns.partition_point(|&o| o <= into_cycle) as u64
    }

    /// Ticks handed out so far (run, not skipped).
    pub fn ticks_run(&self) -> u64 {
        self.next_tick - self.skipped
    }

    /// Ticks skipped because the loop was too far behind.
    pub fn ticks_skipped(&self) -> u64 {
        self.skipped
    }

    /// Whether a tick is due at `now_ns`; a due tick is consumed.
    pub fn due(&mut self, now_ns: u64) -> Due {
        let deadline = self.deadline_of(self.next_tick);
        if now_ns < deadline {
            return Due::Wait {
                deadline_ns: deadline,
            };
        }
        // The newest due tick is due_by − 1 (≥ next_tick, whose deadline passed).
        let behind = self.due_by(now_ns) - 1 - self.next_tick;
        if behind > self.max_backlog {
            // Jump to the newest tick that is due; the ones in between are not run.
            self.skipped += behind;
            self.next_tick += behind;
        }
        let tick = self.next_tick;
        self.next_tick += 1;
        Due::Tick {
            tick,
            deadline_ns: self.deadline_of(tick),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_land_on_absolute_deadlines_whatever_the_wakeup_lateness() {
        let mut s = Schedule::new(1_000, 200.0);
        let mut now = 1_000;
        let mut ticks = 0;
        // Wake up late by a varying amount each time, as a loaded machine would.
        while now < 1_000 + 60_000_000_000 {
            match s.due(now) {
                Due::Tick { tick, deadline_ns } => {
                    assert_eq!(deadline_ns, 1_000 + tick * 5_000_000);
                    ticks += 1;
                }
                Due::Wait { deadline_ns } => now = deadline_ns + (ticks % 7) * 300_000,
            }
        }
        assert_eq!(ticks, 12_000);
        assert_eq!(s.ticks_run(), 12_000);
        assert_eq!(s.ticks_skipped(), 0);
    }

    #[test]
    fn a_long_stall_skips_ticks_instead_of_bursting() {
        let mut s = Schedule::new(0, 100.0);
        assert!(matches!(s.due(0), Due::Tick { tick: 0, .. }));
        // Stalled for 5 s: the next tick is the newest due one, and the rest are counted.
        match s.due(5_000_000_000) {
            Due::Tick { tick, .. } => assert_eq!(tick, 500),
            other => panic!("expected a tick, got {other:?}"),
        }
        assert_eq!(s.ticks_skipped(), 499);
        assert!(matches!(
            s.due(5_000_000_001),
            Due::Wait {
                deadline_ns: 5_010_000_000
            }
        ));
    }

    #[test]
    fn phased_ticks_repeat_the_offsets_every_cycle() {
        let mut s = Schedule::phased(1_000, 10_000_000, vec![2_500_000, 7_500_000]);
        assert_eq!(s.period_ns(), 5_000_000);
        let deadlines: Vec<u64> = (0..5).map(|k| s.deadline_of(k)).collect();
        assert_eq!(
            deadlines,
            [2_501_000, 7_501_000, 12_501_000, 17_501_000, 22_501_000]
        );
        assert!(matches!(
            s.due(1_000),
            Due::Wait {
                deadline_ns: 2_501_000
            }
        ));
        assert!(matches!(s.due(2_501_000), Due::Tick { tick: 0, .. }));
        // Stalled for 5 s: jumps to the newest due tick, at 5.0075 s, and counts the rest.
        match s.due(5_000_000_000 + 8_000_000) {
            Due::Tick { tick, deadline_ns } => {
                assert_eq!(tick, 1001);
                assert_eq!(deadline_ns, 5_007_501_000);
            }
            other => panic!("expected a tick, got {other:?}"),
        }
        assert_eq!(s.ticks_skipped(), 1000);
    }

    #[test]
    fn a_joining_process_starts_on_the_next_cycle() {
        assert_eq!(Schedule::cycle_start_after(100, 10, 50), 100);
        assert_eq!(Schedule::cycle_start_after(100, 10, 100), 100);
        assert_eq!(Schedule::cycle_start_after(100, 10, 101), 110);
        assert_eq!(Schedule::cycle_start_after(100, 10, 110), 110);
    }

    #[test]
    fn without_catch_up_only_the_newest_due_tick_runs() {
        let mut s = Schedule::new(0, 100.0).without_catch_up();
        assert!(matches!(s.due(0), Due::Tick { tick: 0, .. }));
        // 25 ms late: tick 1 was overtaken by tick 2, which runs alone.
        assert!(matches!(s.due(25_000_000), Due::Tick { tick: 2, .. }));
        assert_eq!(s.ticks_skipped(), 1);
        assert!(matches!(
            s.due(25_000_001),
            Due::Wait {
                deadline_ns: 30_000_000
            }
        ));
        // Exactly on time, nothing is skipped.
        assert!(matches!(s.due(30_000_000), Due::Tick { tick: 3, .. }));
        assert_eq!(s.ticks_skipped(), 1);
    }

    #[test]
    fn a_shift_moves_the_next_ticks_and_keeps_the_count() {
        let t0 = 1_000_000_000;
        let mut s = Schedule::new(t0, 100.0);
        assert!(matches!(s.due(t0), Due::Tick { tick: 0, .. }));
        s.shift(3_000_000);
        assert_eq!(s.next_deadline(), t0 + 13_000_000);
        s.shift(-9_000_000); // clamped to half a period
        assert_eq!(s.next_deadline(), t0 + 8_000_000);
        assert!(matches!(
            s.due(t0 + 8_000_000),
            Due::Tick { tick: 1, deadline_ns } if deadline_ns == t0 + 8_000_000
        ));
    }

    #[test]
    fn a_short_backlog_is_caught_up() {
        let mut s = Schedule::new(0, 100.0);
        let mut run = 0;
        while let Due::Tick { .. } = s.due(50_000_000) {
            run += 1;
        }
        assert_eq!(run, 6);
        assert_eq!(s.ticks_skipped(), 0);
    }
}

//! A fixed-rate schedule on absolute deadlines.
//!
//! Tick `k` is due at `start + k·period`, computed from `k` rather than from the previous wake-up,
//! so lateness never accumulates: after 60 s at 200 Hz a loop has run 12 000 ticks. A loop that
//! falls far behind (the process was stopped, the machine stalled) skips the ticks it cannot
//! catch up on instead of running them in a burst, and counts them.

/// A fixed-rate schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    start_ns: u64,
    period_ns: u64,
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
        Self {
            start_ns,
            period_ns,
            next_tick: 0,
            skipped: 0,
            max_backlog: ((rate_hz / 10.0).ceil() as u64).max(10),
        }
    }

    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The absolute deadline of tick `tick`.
    pub fn deadline_of(&self, tick: u64) -> u64 {
        self.start_ns + tick * self.period_ns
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
        let behind = (now_ns - deadline) / self.period_ns;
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

//! Where the top-level polling program puts each sensor's samples.

use std::path::PathBuf;

/// Where the polling program samples one sensor: at `offsets_ns` into every cycle of
/// `cycle_ns`, cycles counted from the pipeline's epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct Polled {
    /// `rate_hz` as written in the file; the program polls the sensor at least this often
    /// (its longest interval is at most 1/rate), which the configuration checked.
    pub written_rate_hz: f64,
    /// The program's cycle, whole nanoseconds ([`PollingSettings::cycle_ns`]).
    pub cycle_ns: u64,
    /// The sensor's slot times from the start of the cycle, ascending.
    pub offsets_ns: Vec<u64>,
}

/// The top-level `polling_program`: a `shmfusion plan-rates --json` file whose slot table the
/// sensors it names follow (README, "plan-rates").
#[derive(Debug, Clone, PartialEq)]
pub struct PollingSettings {
    /// The file, absolute; a relative path in the file is taken from the configuration file's
    /// directory.
    pub path: PathBuf,
    pub program: shmfusion_analysis::rates::PollingProgram,
}

impl PollingSettings {
    /// The cycle in whole nanoseconds. Every process rounds it the same way, so drivers and
    /// the fusion daemon stay in step however long they run (the rounding changes the rate by
    /// less than 1e-7).
    pub fn cycle_ns(&self) -> u64 {
        (self.program.cycle_s() * 1e9).round().max(1.0) as u64
    }

    /// Time from one slot to the next, ns (rounded down).
    pub fn slot_ns(&self) -> u64 {
        self.cycle_ns() / self.program.slots.len() as u64
    }

    /// The slot times of `sensor` from the start of the cycle, ns: slot j at j·cycle/L (so
    /// that the last slot plus one is exactly the cycle). Empty for a sensor not polled.
    pub fn offsets_ns(&self, sensor: &str) -> Vec<u64> {
        let (cycle, slots) = (self.cycle_ns() as u128, self.program.slots.len() as u128);
        self.program
            .slots_of(sensor)
            .into_iter()
            .map(|j| ((j as u128 * cycle + slots / 2) / slots) as u64)
            .collect()
    }

    /// A loop of at least `rate_hz` that repeats with the cycle: n evenly spaced ticks per
    /// cycle (n = ⌈rate·cycle⌉), or, for a loop slower than the cycle, one tick every k cycles
    /// (k = ⌊1/(rate·cycle)⌋). Returned as a phased schedule's (cycle, offsets), ns, from the
    /// cycle start; the mean rate is never below `rate_hz`, so estimators that fit the loop
    /// rate as written fit this one.
    pub fn loop_ticks(&self, rate_hz: f64) -> (u64, Vec<u64>) {
        let cycle = self.cycle_ns();
        let per_cycle = rate_hz * cycle as f64 * 1e-9;
        // The tolerance keeps a rate that already fits the cycle (rate·cycle = n) at n.
        if per_cycle > 1.0 - 1e-9 {
            let n = (per_cycle * (1.0 - 1e-9)).ceil().max(1.0) as u64;
            let offsets = (0..n)
                .map(|j| ((j as u128 * cycle as u128) / n as u128) as u64)
                .collect();
            (cycle, offsets)
        } else {
            let k = ((1.0 / per_cycle) * (1.0 + 1e-9)).floor().max(1.0) as u64;
            (k * cycle, vec![0])
        }
    }
}

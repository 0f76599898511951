//! Counting bad input and logging it at a limited rate.
//!
//! A device that sends garbage sends a lot of it: one warning per bad line would flood the log
//! and cost more than the data. Every bad line is counted by kind; a warning goes out at most once
//! per [`LOG_INTERVAL_NS`], saying how many were left unlogged since the last one.

use std::collections::BTreeMap;

use shmfusion_formats::Problem;
use shmfusion_runtime::clock::monotonic_ns;

/// Least time between two warnings about bad input.
pub const LOG_INTERVAL_NS: u64 = 1_000_000_000;

/// Bad-input counters of one source.
#[derive(Debug, Default)]
pub struct BadInput {
    counts: BTreeMap<Problem, u64>,
    last_log_ns: Option<u64>,
    unlogged: u64,
}

impl BadInput {
    /// Counts one bad line; logs it unless another was logged less than a second ago.
    pub fn report(&mut self, problem: Problem, what: &dyn std::fmt::Display) {
        self.report_at(problem, what, monotonic_ns());
    }

    fn report_at(&mut self, problem: Problem, what: &dyn std::fmt::Display, now_ns: u64) -> bool {
        *self.counts.entry(problem).or_default() += 1;
        let due = self
            .last_log_ns
            .is_none_or(|last| now_ns.saturating_sub(last) >= LOG_INTERVAL_NS);
        if !due {
            self.unlogged += 1;
            return false;
        }
        tracing::warn!(
            problem = problem.name(),
            not_logged_since_last = self.unlogged,
            total_bad = self.total(),
            "bad input skipped: {what}"
        );
        self.last_log_ns = Some(now_ns);
        self.unlogged = 0;
        true
    }

    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }

    pub fn count(&self, problem: Problem) -> u64 {
        self.counts.get(&problem).copied().unwrap_or(0)
    }

    /// `checksum=2 value=1`, for the final report.
    pub fn summary(&self) -> String {
        let parts: Vec<String> = self
            .counts
            .iter()
            .map(|(problem, n)| format!("{}={n}", problem.name()))
            .collect();
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join(" ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_everything_and_logs_at_most_once_a_second() {
        let mut bad = BadInput::default();
        let t0 = 5_000_000_000;
        assert!(bad.report_at(Problem::Checksum, &"a", t0));
        assert!(!bad.report_at(Problem::Checksum, &"b", t0 + 1));
        assert!(!bad.report_at(Problem::Value, &"c", t0 + 999_999_999));
        assert!(bad.report_at(Problem::Binary, &"d", t0 + LOG_INTERVAL_NS));
        assert_eq!(bad.total(), 4);
        assert_eq!(bad.count(Problem::Checksum), 2);
        assert_eq!(bad.summary(), "checksum=2 value=1 binary=1");
    }
}

//! Learning the phase of a periodic stream from its sample times, so that a loop of the same
//! (or a whole-multiple) rate can place its deadlines just after the samples.
//!
//! Each sample time is reduced to its residual against an anchor, modulo the nominal period:
//! a regular stream's residuals cluster (their spread is the publisher's wake-up jitter), an
//! irregular one's spread over the period. The lock reports, for a regular stream, a reference
//! time a tick should follow: a high quantile of the residuals plus a guard, so that nearly
//! every sample of a period is stamped before the tick of that period. It follows a stream
//! that drifts (the window slides), re-anchors when the cluster walks towards the wrap-around,
//! and relocks at once when the stream jumps to a new phase (a restarted driver).

use std::collections::VecDeque;

/// How a [`PhaseLock`] judges a stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseLockSettings {
    /// Residuals the estimate is made of (a sliding window of the newest samples).
    pub window: usize,
    /// Samples needed before the lock holds, and outliers in a row that mean a new phase.
    pub min_samples: usize,
    /// Quantile of the residuals the reference follows: nearly every sample is stamped before
    /// it. It stays within `max_spread` of the median, so that a few very late samples (a
    /// publisher preempted on a loaded machine) do not hold every tick back.
    pub quantile: f64,
    /// Largest spread of the middle 80 % of the residuals (10th to 90th percentile) of a
    /// regular stream, as a fraction of the period.
    pub max_spread: f64,
    /// Added to the high quantile, ns: margin for a sample stamped later than any in the window.
    pub guard_ns: u64,
}

impl Default for PhaseLockSettings {
    fn default() -> Self {
        Self {
            window: 256,
            min_samples: 16,
            quantile: 0.99,
            max_spread: 0.25,
            guard_ns: 20_000,
        }
    }
}

/// The learned phase of one periodic stream.
#[derive(Debug, Clone)]
pub struct PhaseLock {
    settings: PhaseLockSettings,
    period_ns: u64,
    anchor_ns: Option<u64>,
    /// Residuals against `anchor_ns`, in (−period/2, period/2], oldest first.
    residuals: VecDeque<i64>,
    /// The residuals' median at the last [`PhaseLock::reference_ns`]: what a new sample is
    /// judged against (kept, so that [`PhaseLock::saw`] costs no sort).
    centre: Option<i64>,
    outliers_in_a_row: usize,
}

impl PhaseLock {
    /// A lock on a stream of nominal period `period_ns` (≥ 1).
    pub fn new(period_ns: u64, settings: PhaseLockSettings) -> Self {
        Self {
            settings,
            period_ns: period_ns.max(1),
            anchor_ns: None,
            residuals: VecDeque::with_capacity(settings.window + 1),
            centre: None,
            outliers_in_a_row: 0,
        }
    }

    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Records one sample time. Constant time: the window is sorted only when the reference
    /// is asked for.
    pub fn saw(&mut self, sample_ns: u64) {
        let anchor = *self.anchor_ns.get_or_insert(sample_ns);
        let r = self.residual(sample_ns, anchor);
        // A sample far from the cluster: noise once, a new phase if it keeps happening.
        let far = self
            .centre
            .is_some_and(|m| (r - m).unsigned_abs() > self.period_ns / 4);
        self.outliers_in_a_row = if far { self.outliers_in_a_row + 1 } else { 0 };
        self.residuals.push_back(r);
        if self.outliers_in_a_row >= self.settings.min_samples {
            // The stream moved: keep only the samples of its new phase.
            let keep = self.outliers_in_a_row;
            self.residuals.drain(..self.residuals.len() - keep);
            self.outliers_in_a_row = 0;
            self.centre = None;
        }
        while self.residuals.len() > self.settings.window {
            self.residuals.pop_front();
        }
    }

    /// A time the ticks of a loop locked to this stream should fall on (modulo the period):
    /// just after the stream's samples. `None` while the stream is unknown or irregular.
    pub fn reference_ns(&mut self) -> Option<u64> {
        self.anchor_ns?;
        if self.residuals.len() < self.settings.min_samples {
            return None;
        }
        self.recentre();
        let anchor = self.anchor_ns?;
        let mut sorted: Vec<i64> = self.residuals.iter().copied().collect();
        sorted.sort_unstable();
        self.centre = Some(sorted[sorted.len() / 2]);
        let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        let spread_limit = (self.settings.max_spread * self.period_ns as f64) as i64;
        if at(0.9) - at(0.1) > spread_limit {
            return None;
        }
        let high = at(self.settings.quantile).min(at(0.5) + spread_limit);
        // Anchors are sample times, so this stays far above zero.
        Some((anchor as i64 + high + self.settings.guard_ns as i64).max(0) as u64)
    }

    /// `t` against `anchor`, modulo the period, in (−period/2, period/2].
    fn residual(&self, t: u64, anchor: u64) -> i64 {
        let p = self.period_ns as i128;
        let mut r = (t as i128 - anchor as i128).rem_euclid(p);
        if r > p / 2 {
            r -= p;
        }
        r as i64
    }

    fn median(&self) -> Option<i64> {
        if self.residuals.is_empty() {
            return None;
        }
        let mut sorted: Vec<i64> = self.residuals.iter().copied().collect();
        sorted.sort_unstable();
        Some(sorted[sorted.len() / 2])
    }

    /// Moves the anchor to the cluster's middle once it has walked an eighth of a period away,
    /// so that a drifting stream never reaches the wrap-around at half a period.
    fn recentre(&mut self) {
        let (Some(anchor), Some(median)) = (self.anchor_ns, self.median()) else {
            return;
        };
        if median.unsigned_abs() <= self.period_ns / 8 {
            return;
        }
        let new_anchor = (anchor as i64 + median).max(0) as u64;
        let period = self.period_ns;
        for r in self.residuals.iter_mut() {
            let t = (anchor as i64 + *r).max(0) as u64;
            let p = period as i128;
            let mut d = (t as i128 - new_anchor as i128).rem_euclid(p);
            if d > p / 2 {
                d -= p;
            }
            *r = d as i64;
        }
        self.anchor_ns = Some(new_anchor);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 5_000_000;

    /// Deterministic jitter in [0, amplitude) ns.
    fn jitter(i: u64, amplitude: u64) -> u64 {
        (i.wrapping_mul(2_654_435_761) >> 7) % amplitude.max(1)
    }

    fn ref_phase(lock: &mut PhaseLock) -> u64 {
        lock.reference_ns().unwrap() % P
    }

    #[test]
    fn a_regular_stream_locks_just_after_its_samples() {
        let mut lock = PhaseLock::new(P, PhaseLockSettings::default());
        let phase = 1_234_567;
        for i in 0..15 {
            lock.saw(10_000_000_000 + i * P + phase + jitter(i, 40_000));
            assert!(lock.reference_ns().is_none(), "not before min_samples");
        }
        for i in 15..200 {
            lock.saw(10_000_000_000 + i * P + phase + jitter(i, 40_000));
        }
        let r = ref_phase(&mut lock);
        // After (nearly) every sample's stamp, by at most the jitter plus the guard.
        assert!(r >= phase + 35_000 && r <= phase + 40_000 + 20_000, "{r}");
    }

    #[test]
    fn an_irregular_stream_does_not_lock() {
        let mut lock = PhaseLock::new(P, PhaseLockSettings::default());
        for i in 0..300 {
            lock.saw(i * P + jitter(i, P));
        }
        assert!(lock.reference_ns().is_none());
    }

    #[test]
    fn a_drifting_stream_is_followed_across_the_wrap_around() {
        let mut lock = PhaseLock::new(P, PhaseLockSettings::default());
        // 200 ppm slow: the phase walks a whole period in 5000 samples.
        let actual = (P as f64 * 1.0002) as u64;
        for i in 0..12_000u64 {
            let t = 1_000_000_000 + i * actual;
            lock.saw(t);
            if i > 200 && i % 500 == 0 {
                let want = (t + 20_000) % P;
                let got = ref_phase(&mut lock);
                let d = (got as i64 - want as i64).rem_euclid(P as i64);
                let d = d.min(P as i64 - d);
                // Lags the drift by at most half a window of samples (128 · 1 µs) and the guard.
                assert!(d < 150_000, "sample {i}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn a_restarted_stream_is_relocked_within_min_samples() {
        let mut lock = PhaseLock::new(P, PhaseLockSettings::default());
        for i in 0..200 {
            lock.saw(i * P + 1_000_000);
        }
        assert_eq!(ref_phase(&mut lock), 1_020_000);
        for i in 200..200 + 16 {
            lock.saw(i * P + 3_500_000);
        }
        assert_eq!(ref_phase(&mut lock), 3_520_000);
    }
}

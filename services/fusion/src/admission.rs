//! Which received samples the estimators get: the daemon's drop policy.
//!
//! Every sample of a sensor passes these gates in order; the first that refuses it decides
//! what it is counted as:
//!
//! 1. **corrupt** — the runtime's screening ([`shmfusion_runtime::screen`]): NaN or infinity,
//!    out of range, a time from the future, time going backwards or a repeated sequence number
//!    from the same publisher (the engine then checks the values against its own limits);
//! 2. **out of order** — not newer than the newest sample already admitted from this sensor
//!    (from any publisher: an estimator must never step back in time);
//! 3. **flood** — beyond a token bucket that admits [`FLOOD_FACTOR`] times the sensor's
//!    nominal rate with a burst of [`BURST_S`] worth of samples. The bucket fills with the
//!    samples' own times, not with the time they are read: a backlog the daemon reads late
//!    (it was held up itself) passes whole, a driver catching up after a hiccup passes, a
//!    publisher sending 100 times too fast has the excess dropped, the first samples of each
//!    interval kept at twice the nominal rate. (A sample's time cannot run ahead of the clock:
//!    the screening refuses times from the future.) This bounds what one tick handles however
//!    fast samples come.
//!
//! Nothing refused reaches an estimator, so no NaN can get into the fused state from outside.

use shm_types::{CorruptCounts, Payload};
use shmfusion_runtime::screen::{self, Fault, OrderCheck, Plausible};

/// Samples of a sensor are admitted up to this multiple of its nominal rate (the health
/// monitor calls a publisher above it a flood).
pub const FLOOD_FACTOR: f64 = 2.0;
/// The burst the token bucket allows, seconds of samples at the admitted rate.
pub const BURST_S: f64 = 0.1;

/// The verdict on one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Admitted,
    Corrupt(Fault),
    OutOfOrder,
    Flood,
}

/// What one sensor's gate refused so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Refusals {
    /// Samples let through (not a refusal: the count the others are measured against).
    pub admitted: u64,
    pub corrupt: CorruptCounts,
    pub out_of_order: u64,
    pub flood: u64,
}

impl Refusals {
    pub fn total(&self) -> u64 {
        self.corrupt.total() + self.out_of_order + self.flood
    }

    pub fn to_json(self) -> serde_json::Value {
        serde_json::json!({
            "admitted": self.admitted,
            "non_finite": self.corrupt.non_finite,
            "out_of_range": self.corrupt.out_of_range,
            "time_backwards": self.corrupt.time_backwards,
            "duplicate_seq": self.corrupt.duplicate_seq,
            "out_of_order": self.out_of_order,
            "flood": self.flood,
        })
    }
}

/// The gate of one sensor.
#[derive(Debug, Clone)]
pub struct Gate {
    order: OrderCheck,
    newest_admitted_ns: Option<u64>,
    rate_hz: f64,
    capacity: f64,
    tokens: f64,
    refilled_ns: Option<u64>,
    pub refusals: Refusals,
}

impl Gate {
    pub fn new(nominal_rate_hz: f64) -> Self {
        let rate_hz = FLOOD_FACTOR * nominal_rate_hz;
        let capacity = (rate_hz * BURST_S).max(2.0);
        Self {
            order: OrderCheck::default(),
            newest_admitted_ns: None,
            rate_hz,
            capacity,
            tokens: capacity,
            refilled_ns: None,
            refusals: Refusals::default(),
        }
    }

    /// Judges one sample received at `now_ns`.
    pub fn judge<T: Plausible + Payload>(&mut self, sample: &T, now_ns: u64) -> Verdict {
        let verdict = self.verdict(sample, now_ns);
        match verdict {
            Verdict::Admitted => {
                self.refusals.admitted += 1;
                self.tokens -= 1.0;
                self.newest_admitted_ns = Some(sample.header().sample_ns);
            }
            Verdict::Corrupt(fault) => screen::count(&mut self.refusals.corrupt, fault),
            Verdict::OutOfOrder => self.refusals.out_of_order += 1,
            Verdict::Flood => self.refusals.flood += 1,
        }
        verdict
    }

    fn verdict<T: Plausible + Payload>(&mut self, sample: &T, now_ns: u64) -> Verdict {
        if let Some(fault) = screen::screen(sample, &mut self.order, now_ns) {
            return Verdict::Corrupt(fault);
        }
        let sample_ns = sample.header().sample_ns;
        if self
            .newest_admitted_ns
            .is_some_and(|newest| sample_ns <= newest)
        {
            return Verdict::OutOfOrder;
        }
        if let Some(last) = self.refilled_ns {
            let elapsed_s = sample_ns.saturating_sub(last) as f64 * 1e-9;
            self.tokens = (self.tokens + elapsed_s * self.rate_hz).min(self.capacity);
        }
        self.refilled_ns = Some(sample_ns);
        if self.tokens < 1.0 {
            return Verdict::Flood;
        }
        Verdict::Admitted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::ImuSample;

    const MS: u64 = 1_000_000;

    fn imu(seq: u64, sample_ns: u64) -> ImuSample {
        let mut s = ImuSample {
            specific_force_m_s2: [0.0, 0.0, 9.81],
            temperature_c: 25.0,
            ..Default::default()
        };
        s.header.seq = seq;
        s.header.sample_ns = sample_ns;
        s
    }

    #[test]
    fn a_hundredfold_flood_is_cut_to_twice_the_nominal_rate() {
        // 100 Hz nominal, 10 kHz arriving for one second.
        let mut gate = Gate::new(100.0);
        let mut admitted = 0;
        for i in 0..10_000u64 {
            let t = 1_000 * MS + i * 100_000;
            if gate.judge(&imu(i, t), t) == Verdict::Admitted {
                admitted += 1;
            }
        }
        // 200 per second plus the burst of 20.
        assert!((215..=225).contains(&admitted), "{admitted}");
        assert_eq!(gate.refusals.flood, 10_000 - admitted);
    }

    #[test]
    fn a_backlog_read_late_passes_whole() {
        // The reader was held up for 300 ms: 60 samples of a 200 Hz sensor in one drain.
        let mut gate = Gate::new(200.0);
        for i in 0..60 {
            let t = 1_000 * MS + i * 5 * MS;
            assert_eq!(gate.judge(&imu(i, t), 1_300 * MS), Verdict::Admitted, "{i}");
        }
    }

    #[test]
    fn a_catch_up_burst_passes_and_bad_samples_are_named() {
        let mut gate = Gate::new(200.0);
        // Ten samples in one go, as a driver that was held up for 50 ms sends them.
        for i in 0..10 {
            let t = 1_000 * MS + i * 5 * MS;
            assert_eq!(gate.judge(&imu(i, t), 1_050 * MS), Verdict::Admitted);
        }
        let now = 1_060 * MS;
        let mut nan = imu(10, 1_055 * MS);
        nan.angular_rate_rad_s[2] = f64::NAN;
        assert_eq!(gate.judge(&nan, now), Verdict::Corrupt(Fault::NonFinite));
        assert_eq!(gate.judge(&imu(11, 1_056 * MS), now), Verdict::Admitted);
        assert_eq!(
            gate.judge(&imu(11, 1_057 * MS), now),
            Verdict::Corrupt(Fault::DuplicateSeq)
        );
        assert_eq!(
            gate.judge(&imu(12, 1_040 * MS), now),
            Verdict::Corrupt(Fault::TimeBackwards)
        );
        assert_eq!(
            gate.judge(&imu(13, now + 50 * MS), now),
            Verdict::Corrupt(Fault::OutOfRange)
        );
        // Another publisher's sample older than the newest admitted one.
        let mut other = imu(0, 1_044 * MS);
        other.header.source_id = 9;
        assert_eq!(gate.judge(&other, now), Verdict::OutOfOrder);
        assert_eq!(gate.judge(&imu(14, 1_058 * MS), now), Verdict::Admitted);
        let r = gate.refusals;
        assert_eq!((r.corrupt.total(), r.out_of_order, r.flood), (4, 1, 0));
        assert_eq!(r.total(), 5);
    }
}

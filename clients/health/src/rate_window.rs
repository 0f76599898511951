//! A publisher's rate over the last second, counted by the samples' own publish times.
//!
//! Counting by receive time calls a publisher that merely resumed a flood: a reader that was
//! held up (or a channel whose queue was drained late) receives a second's samples at once.
//! Their publish times are still spread over the second they were sent in, so counting by
//! those sees the rate the publisher really had. A real flood (a second publisher, a driver
//! gone wild) sends its samples close together in publish time too, and shows at once.

/// Width of one counting bucket, ns.
const BUCKET_NS: u64 = 10_000_000;
/// Buckets in the window: one second.
const BUCKETS: usize = 100;
/// The window, ns.
pub const WINDOW_NS: u64 = BUCKET_NS * BUCKETS as u64;

#[derive(Debug, Clone)]
pub struct RateWindow {
    /// Per bucket: which bucket number (publish time / [`BUCKET_NS`]) it counts, and how many.
    buckets: [(u64, u32); BUCKETS],
    first_publish_ns: Option<u64>,
}

/// What the window holds at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Samples published within the window.
    pub count: u64,
    /// The window's length, s: a second, or less while the publisher is new.
    pub span_s: f64,
}

impl Measured {
    pub fn rate_hz(&self) -> f64 {
        self.count as f64 / self.span_s
    }
}

impl Default for RateWindow {
    fn default() -> Self {
        Self {
            buckets: [(u64::MAX, 0); BUCKETS],
            first_publish_ns: None,
        }
    }
}

impl RateWindow {
    /// Counts a sample published at `publish_ns`.
    pub fn saw(&mut self, publish_ns: u64) {
        self.first_publish_ns = Some(
            self.first_publish_ns
                .map_or(publish_ns, |f| f.min(publish_ns)),
        );
        let bucket = publish_ns / BUCKET_NS;
        let slot = &mut self.buckets[(bucket % BUCKETS as u64) as usize];
        if slot.0 != bucket {
            // Older than what the slot counts: outside any window still to be measured.
            if slot.0 != u64::MAX && bucket < slot.0 {
                return;
            }
            *slot = (bucket, 0);
        }
        slot.1 = slot.1.saturating_add(1);
    }

    /// The samples published in the window ending at `now_ns`, once the window is at least
    /// `min_span_ns` long (`None` before).
    pub fn measure(&self, now_ns: u64, min_span_ns: u64) -> Option<Measured> {
        let first = self.first_publish_ns?;
        let span_ns = now_ns.saturating_sub(first).min(WINDOW_NS);
        if span_ns < min_span_ns.max(1) {
            return None;
        }
        // Whole buckets: the one of `now_ns` and the ones before it within the window.
        let newest = now_ns / BUCKET_NS;
        let oldest = newest.saturating_sub(BUCKETS as u64 - 1);
        let count = self
            .buckets
            .iter()
            .filter(|(b, _)| *b != u64::MAX && (oldest..=newest).contains(b))
            .map(|&(_, n)| n as u64)
            .sum();
        Some(Measured {
            count,
            span_s: span_ns as f64 * 1e-9,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn a_steady_publisher_measures_its_rate() {
        let mut w = RateWindow::default();
        for i in 0..300 {
            w.saw(10_000 * MS + i * 5 * MS);
        }
        let m = w.measure(10_000 * MS + 1_495 * MS, 200 * MS).unwrap();
        assert!((m.rate_hz() - 200.0).abs() < 3.0, "{m:?}");
    }

    #[test]
    fn a_backlog_received_at_once_is_no_flood() {
        let mut w = RateWindow::default();
        // 3 s of 200 Hz, received all at the end (the reader was stopped): measured at the
        // end, the window holds only the last second's 200.
        for i in 0..600 {
            w.saw(5_000 * MS + i * 5 * MS);
        }
        let m = w.measure(5_000 * MS + 3_000 * MS, 200 * MS).unwrap();
        assert!((m.rate_hz() - 200.0).abs() < 3.0, "{m:?}");
    }

    #[test]
    fn a_flood_shows_within_the_minimum_span() {
        let mut w = RateWindow::default();
        for i in 0..2_000 {
            w.saw(1_000 * MS + i * MS / 10); // 10 kHz for 200 ms
        }
        assert!(
            w.measure(1_100 * MS, 200 * MS).is_none(),
            "too early to judge"
        );
        let m = w.measure(1_200 * MS, 200 * MS).unwrap();
        assert!(m.rate_hz() > 9_000.0, "{m:?}");
    }
}

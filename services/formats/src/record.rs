//! What a reader yields: one [`SensorSample`] (the registry's sample of any kind), with its
//! time in its header.
//!
//! `header().sample_ns` is the sample time. For the text formats it is the file's own time
//! (x-io seconds, the device's counter), converted to nanoseconds and not moved; for MCAP logs
//! it is the logged header, untouched, and so are `seq`, `publish_ns` and `source_id`. A
//! consumer that replays in real time takes differences of sample times, never their origin.

use shm_types::Header;
pub use shm_types::SensorSample;

/// A header carrying only a sample time, for the readers that make new samples.
pub(crate) fn header_at(sample_ns: u64) -> Header {
    Header {
        sample_ns,
        ..Header::default()
    }
}

/// Seconds (as read from a file) to nanoseconds; `None` for negative, non-finite or too large
/// values, which no sample time can be.
pub(crate) fn seconds_to_ns(seconds: f64) -> Option<u64> {
    let ns = (seconds * 1e9).round();
    (seconds.is_finite() && ns >= 0.0 && ns < u64::MAX as f64).then_some(ns as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_convert_and_reject_impossible_times() {
        assert_eq!(seconds_to_ns(0.010078907), Some(10_078_907));
        assert_eq!(seconds_to_ns(-1e-3), None);
        assert_eq!(seconds_to_ns(f64::NAN), None);
        assert_eq!(seconds_to_ns(1e30), None);
    }
}

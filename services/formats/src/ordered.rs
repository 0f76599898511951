//! Putting records into time order with a bounded look-ahead.
//!
//! The text formats are in time order already. An MCAP log is in the logger's drain order: each
//! channel in time order, but channels interleaved in batches. A consumer that feeds estimators
//! needs one time-ordered stream, and must not load a whole log to get it: [`TimeOrdered`] holds
//! records until a record at least `horizon_ns` newer has been read, then releases them oldest
//! first. A record that arrives later than the horizon is still passed on (never dropped) and
//! counted in [`TimeOrdered::late`].

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::error::FormatError;
use crate::record::SensorSample;

/// Look-ahead that covers the logger's batching (it drains every channel at least every few
/// hundred milliseconds).
pub const DEFAULT_HORIZON_NS: u64 = 2_000_000_000;

/// A record in the heap, ordered by time, then by arrival (stable for equal times).
struct Pending {
    key: (u64, u64),
    record: SensorSample,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key.cmp(&other.key)
    }
}

/// `inner`'s records in time order (see the module documentation). Errors pass straight on.
pub struct TimeOrdered<I> {
    inner: I,
    horizon_ns: u64,
    heap: BinaryHeap<Reverse<Pending>>,
    newest_ns: u64,
    released_ns: u64,
    arrivals: u64,
    late: u64,
    inner_done: bool,
}

impl<I: Iterator<Item = Result<SensorSample, FormatError>>> TimeOrdered<I> {
    pub fn new(inner: I, horizon_ns: u64) -> Self {
        TimeOrdered {
            inner,
            horizon_ns,
            heap: BinaryHeap::new(),
            newest_ns: 0,
            released_ns: 0,
            arrivals: 0,
            late: 0,
            inner_done: false,
        }
    }

    /// Records that arrived after a newer one had already been released.
    pub fn late(&self) -> u64 {
        self.late
    }

    fn ready(&self) -> bool {
        match self.heap.peek() {
            Some(Reverse(oldest)) => {
                self.inner_done || self.newest_ns.saturating_sub(oldest.key.0) >= self.horizon_ns
            }
            None => false,
        }
    }
}

impl<I: Iterator<Item = Result<SensorSample, FormatError>>> Iterator for TimeOrdered<I> {
    type Item = Result<SensorSample, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.ready() && !self.inner_done {
            match self.inner.next() {
                None => self.inner_done = true,
                Some(Err(e)) => return Some(Err(e)),
                Some(Ok(record)) => {
                    let t = record.sample_ns();
                    if t < self.released_ns {
                        self.late += 1;
                        return Some(Ok(record));
                    }
                    self.newest_ns = self.newest_ns.max(t);
                    self.arrivals += 1;
                    self.heap.push(Reverse(Pending {
                        key: (t, self.arrivals),
                        record,
                    }));
                }
            }
        }
        let Reverse(oldest) = self.heap.pop()?;
        self.released_ns = oldest.key.0;
        Some(Ok(oldest.record))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::{ImuSample, MagSample};

    fn imu(t: u64) -> Result<SensorSample, FormatError> {
        let mut s = ImuSample::default();
        s.header.sample_ns = t;
        Ok(SensorSample::Imu(s))
    }

    fn mag(t: u64) -> Result<SensorSample, FormatError> {
        let mut s = MagSample::default();
        s.header.sample_ns = t;
        Ok(SensorSample::Magnetometer(s))
    }

    #[test]
    fn batches_are_merged_into_time_order() {
        let input = vec![
            imu(0),
            imu(10),
            imu(20),
            mag(5),
            mag(15),
            imu(30),
            mag(25),
            imu(100),
        ];
        let mut ordered = TimeOrdered::new(input.into_iter(), 50);
        let times: Vec<u64> = ordered.by_ref().map(|r| r.unwrap().sample_ns()).collect();
        assert_eq!(times, vec![0, 5, 10, 15, 20, 25, 30, 100]);
        assert_eq!(ordered.late(), 0);
    }

    #[test]
    fn records_beyond_the_horizon_are_passed_on_and_counted() {
        let input = vec![imu(0), imu(100), imu(200), mag(1)];
        let mut ordered = TimeOrdered::new(input.into_iter(), 50);
        let times: Vec<u64> = ordered.by_ref().map(|r| r.unwrap().sample_ns()).collect();
        assert_eq!(times.len(), 4);
        assert_eq!(ordered.late(), 1);
    }
}

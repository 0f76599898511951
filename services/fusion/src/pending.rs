//! IMU samples received but not yet due: each waits for the first tick at or after its time.

use std::collections::VecDeque;

use shm_types::ImuSample;

/// IMU samples kept for one tick at most; a flood beyond this drops the oldest (and counts them),
/// so a tick's work stays bounded.
pub const MAX_PENDING_IMU: usize = 256;

/// The waiting samples and the times of those handed over, for the states' `imu_sample_ns`.
#[derive(Default)]
pub struct PendingImu {
    queue: VecDeque<ImuSample>,
    /// Dropped to keep within [`MAX_PENDING_IMU`].
    pub dropped: u64,
    /// Newest time handed over at an earlier tick.
    before: Option<u64>,
    /// Times handed over at this tick, ascending.
    this_tick: Vec<u64>,
}

impl PendingImu {
    pub fn push(&mut self, sample: ImuSample) {
        if self.queue.len() == MAX_PENDING_IMU {
            self.queue.pop_front();
            self.dropped += 1;
        }
        self.queue.push_back(sample);
    }

    /// Hands every sample stamped at or before `deadline_ns` to `take`, in time order (samples
    /// of several IMUs, or a late one, may have come out of order); later ones keep waiting.
    pub fn take_due(&mut self, deadline_ns: u64, mut take: impl FnMut(&ImuSample)) {
        if let Some(&newest) = self.this_tick.last() {
            self.before = Some(newest);
        }
        self.this_tick.clear();
        self.queue
            .make_contiguous()
            .sort_by_key(|s| s.header.sample_ns);
        let due = self
            .queue
            .partition_point(|s| s.header.sample_ns <= deadline_ns);
        for sample in self.queue.drain(..due) {
            self.this_tick.push(sample.header.sample_ns);
            take(&sample);
        }
    }

    /// The time of the newest sample handed over at or before `t_ns`: the newest IMU sample an
    /// estimate at `t_ns` holds.
    pub fn newest_taken_at(&self, t_ns: u64) -> Option<u64> {
        let n = self.this_tick.partition_point(|&s| s <= t_ns);
        n.checked_sub(1).map(|i| self.this_tick[i]).or(self.before)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu(t: u64) -> ImuSample {
        let mut s = ImuSample::default();
        s.header.sample_ns = t;
        s
    }

    #[test]
    fn due_samples_go_in_time_order_and_the_newest_before_a_tick_is_known() {
        let mut p = PendingImu::default();
        for t in [30, 10, 20, 50] {
            p.push(imu(t));
        }
        let mut taken = Vec::new();
        p.take_due(40, |s| taken.push(s.header.sample_ns));
        assert_eq!(taken, [10, 20, 30]);
        assert_eq!(p.newest_taken_at(25), Some(20));
        assert_eq!(p.newest_taken_at(5), None);
        p.take_due(60, |_| {});
        assert_eq!(p.newest_taken_at(55), Some(50));
        assert_eq!(
            p.newest_taken_at(45),
            Some(30),
            "the previous tick's newest"
        );
    }

    #[test]
    fn a_flood_drops_the_oldest_and_counts_them() {
        let mut p = PendingImu::default();
        for t in 0..(MAX_PENDING_IMU as u64 + 10) {
            p.push(imu(t));
        }
        assert_eq!(p.dropped, 10);
        let mut first = None;
        p.take_due(u64::MAX, |s| {
            first.get_or_insert(s.header.sample_ns);
        });
        assert_eq!(first, Some(10));
    }
}

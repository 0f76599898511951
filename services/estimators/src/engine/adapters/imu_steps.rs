//! The step bookkeeping every IMU-driven adapter shares: the time since the previous IMU
//! sample, and the newest sample for extrapolating to a tick.

use crate::engine::sample::ImuSample;

/// The previous IMU sample, to turn sample times into steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct ImuSteps {
    previous: Option<ImuSample>,
}

impl ImuSteps {
    /// The step from the previous sample to `imu` (`None` for the first), and remembers `imu`.
    /// Time going backwards or standing still is `Some(step <= 0)`: the filters refuse it.
    pub fn step(&mut self, imu: &ImuSample) -> Option<f64> {
        let step = self.previous.map(|p| imu.t_s - p.t_s);
        self.previous = Some(*imu);
        step
    }

    /// The newest sample taken.
    pub fn newest(&self) -> Option<&ImuSample> {
        self.previous.as_ref()
    }
}

/// Whether the resets counter moved since `seen`, updating `seen`.
pub fn new_reset(resets: u64, seen: &mut u64) -> bool {
    let fresh = resets != *seen;
    *seen = resets;
    fresh
}

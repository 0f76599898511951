//! Wheel odometry (dissertation §1.2.3): a differential-drive robot's two encoder counts turned
//! into wheel speeds, the body's forward speed and its yaw rate, with the robot's wheel radius,
//! track and encoder resolution. One conversion for every source (the simulator, replay, a
//! serial encoder board), so they all mean the same by a count.

use shm_types::{Header, OdometrySample};

/// The geometry the counts are read with (the configuration's `wheel_radius_m`, `track_m`,
/// `ticks_per_rev`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    /// Rolling radius of each drive wheel, m.
    pub wheel_radius_m: f64,
    /// Distance between the two wheels' contact points, m.
    pub track_m: f64,
    /// Encoder counts per wheel revolution.
    pub ticks_per_rev: u32,
}

impl Default for Wheels {
    /// A small indoor robot: 50 mm wheels on a 300 mm track, 1024-count encoders.
    fn default() -> Self {
        Wheels {
            wheel_radius_m: 0.05,
            track_m: 0.30,
            ticks_per_rev: 1024,
        }
    }
}

impl Wheels {
    /// Rim travel of one count, m.
    pub fn metres_per_tick(&self) -> f64 {
        std::f64::consts::TAU * self.wheel_radius_m / self.ticks_per_rev as f64
    }

    /// The sample for counts `(left, right)` at `sample_ns`, `dt_s` after the counts
    /// `previous` (`None` for the first reading, whose speeds are zero). Counts wrap as the
    /// encoder's signed 64-bit counter does.
    pub fn sample(
        &self,
        sample_ns: u64,
        (left, right): (i64, i64),
        previous: Option<(i64, i64)>,
        dt_s: f64,
    ) -> OdometrySample {
        let (left_speed_m_s, right_speed_m_s) = match previous {
            Some((l0, r0)) if dt_s > 0.0 => {
                let k = self.metres_per_tick() / dt_s;
                (
                    left.wrapping_sub(l0) as f64 * k,
                    right.wrapping_sub(r0) as f64 * k,
                )
            }
            _ => (0.0, 0.0),
        };
        OdometrySample {
            header: Header {
                sample_ns,
                ..Default::default()
            },
            left_ticks: left,
            right_ticks: right,
            left_speed_m_s,
            right_speed_m_s,
            forward_speed_m_s: 0.5 * (left_speed_m_s + right_speed_m_s),
            yaw_rate_rad_s: (right_speed_m_s - left_speed_m_s) / self.track_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_become_speeds_and_a_turn() {
        let wheels = Wheels::default();
        let per_rev = wheels.ticks_per_rev as i64;
        // In 1 s the left wheel turns once, the right twice: rims 0.314 and 0.628 m/s.
        let s = wheels.sample(2_000_000_000, (per_rev, 2 * per_rev), Some((0, 0)), 1.0);
        let rim = std::f64::consts::TAU * 0.05;
        assert!((s.left_speed_m_s - rim).abs() < 1e-12);
        assert!((s.right_speed_m_s - 2.0 * rim).abs() < 1e-12);
        assert!((s.forward_speed_m_s - 1.5 * rim).abs() < 1e-12);
        assert!((s.yaw_rate_rad_s - rim / 0.30).abs() < 1e-12);
        let first = wheels.sample(0, (5, 5), None, 0.02);
        assert_eq!((first.forward_speed_m_s, first.left_ticks), (0.0, 5));
        // Backwards counts down.
        let back = wheels.sample(0, (-10, -10), Some((0, 0)), 0.02);
        assert!(back.forward_speed_m_s < 0.0 && back.yaw_rate_rad_s == 0.0);
    }
}

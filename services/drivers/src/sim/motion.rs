//! The simulated motion: at rest, then slow rotations about each axis in turn, repeating.
//!
//! One cycle lasts [`CYCLE_S`]: 2 s level at rest, then 6 s each of a roll, a pitch and a yaw
//! excursion shaped `A·(1 − cos(2πu/6))/2` (smooth in angle and rate, back to zero at the end).
//! Only one angle moves at a time and the position stays fixed, so every sensor's truth follows
//! in closed form.

use std::f64::consts::TAU;

use nalgebra::{UnitQuaternion, Vector3};

/// Length of one motion cycle, s.
pub const CYCLE_S: f64 = 20.0;
const REST_S: f64 = 2.0;
const SEGMENT_S: f64 = 6.0;
/// Peak excursions of roll, pitch and yaw, rad.
const AMPLITUDE_RAD: [f64; 3] = [
    30.0 * (TAU / 360.0),
    20.0 * (TAU / 360.0),
    90.0 * (TAU / 360.0),
];

/// The simulated body's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Roll, pitch, yaw (Z-Y-X, body FLU to navigation ENU), rad.
    pub euler: [f64; 3],
    /// Rates of the Euler angles, rad/s.
    pub euler_rates: [f64; 3],
}

impl BodyState {
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.euler[0], self.euler[1], self.euler[2])
    }

    /// Body angular rate (FLU), rad/s, from the Euler rates (Z-Y-X kinematics).
    pub fn body_rate(&self) -> Vector3<f64> {
        let [r, p, _] = self.euler;
        let [dr, dp, dy] = self.euler_rates;
        Vector3::new(
            dr - dy * p.sin(),
            dp * r.cos() + dy * r.sin() * p.cos(),
            -dp * r.sin() + dy * r.cos() * p.cos(),
        )
    }
}

/// The body's state `t_s` seconds after the motion epoch (before it: at rest).
pub fn body_state(t_s: f64) -> BodyState {
    let mut euler = [0.0; 3];
    let mut euler_rates = [0.0; 3];
    if t_s > 0.0 {
        let u = (t_s % CYCLE_S) - REST_S;
        if u >= 0.0 {
            let axis = ((u / SEGMENT_S) as usize).min(2);
            let s = u - axis as f64 * SEGMENT_S;
            let w = TAU / SEGMENT_S;
            euler[axis] = AMPLITUDE_RAD[axis] * (1.0 - (w * s).cos()) / 2.0;
            euler_rates[axis] = AMPLITUDE_RAD[axis] * w * (w * s).sin() / 2.0;
        }
    }
    BodyState { euler, euler_rates }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rests_then_rotates_about_each_axis_in_turn() {
        assert_eq!(body_state(-1.0).euler, [0.0; 3]);
        assert_eq!(body_state(1.0).euler, [0.0; 3]);
        let roll_peak = body_state(REST_S + 3.0);
        assert!((roll_peak.euler[0] - AMPLITUDE_RAD[0]).abs() < 1e-12);
        let pitch_peak = body_state(REST_S + 9.0);
        assert!((pitch_peak.euler[1] - AMPLITUDE_RAD[1]).abs() < 1e-12);
        assert_eq!(pitch_peak.euler[0], 0.0);
        let yaw_peak = body_state(REST_S + 15.0);
        assert!((yaw_peak.euler[2] - AMPLITUDE_RAD[2]).abs() < 1e-12);
        // Periodic.
        assert_eq!(body_state(5.0), body_state(5.0 + CYCLE_S));
    }

    #[test]
    fn rates_are_the_derivatives_of_the_angles() {
        let h = 1e-6;
        for i in 0..200 {
            let t = i as f64 * 0.1 + 0.05;
            let (a, b) = (body_state(t - h), body_state(t + h));
            for axis in 0..3 {
                let numeric = (b.euler[axis] - a.euler[axis]) / (2.0 * h);
                assert!(
                    (numeric - body_state(t).euler_rates[axis]).abs() < 1e-6,
                    "t={t}"
                );
            }
        }
    }
}

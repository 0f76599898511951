//! The engine's output: one estimator's state at one of its ticks.

use nalgebra::{UnitQuaternion, Vector3};

use crate::attitude::quaternion_from_euler;
use crate::complementary::Euler;

/// Number of variances an estimate carries: attitude (roll, pitch, yaw), velocity (3), position
/// (3), gyro bias (3), accelerometer bias (3). Same order as `shm_types::COVARIANCE_STATES`.
pub const COVARIANCE_STATES: usize = 15;

/// The variance value meaning "this state is not estimated".
pub const NOT_ESTIMATED: f64 = -1.0;

/// One estimator's state at time `t_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub t_s: f64,
    /// Body (FLU) to navigation (ENU).
    pub attitude: UnitQuaternion<f64>,
    pub euler: Euler,
    /// Body angular rate, bias-corrected where the estimator knows the bias, rad/s.
    pub angular_rate: Vector3<f64>,
    /// Acceleration, gravity removed, navigation frame, m/s².
    pub acceleration: Vector3<f64>,
    /// Velocity, navigation frame, m/s; `None` when not estimated.
    pub velocity: Option<Vector3<f64>>,
    /// Position from the start point, navigation frame, m; `None` when not estimated.
    pub position: Option<Vector3<f64>>,
    /// Variances; [`NOT_ESTIMATED`] for states this estimator does not have.
    pub covariance_diagonal: [f64; COVARIANCE_STATES],
    /// The estimator found itself diverged and reset since its previous output.
    pub diverged_reset: bool,
}

impl Estimate {
    /// An attitude-only estimate from Euler angles; the rest not estimated.
    pub fn attitude_only(t_s: f64, euler: Euler, angular_rate: Vector3<f64>) -> Self {
        Self {
            t_s,
            attitude: quaternion_from_euler(euler.roll, euler.pitch, euler.yaw),
            euler,
            angular_rate,
            acceleration: Vector3::zeros(),
            velocity: None,
            position: None,
            covariance_diagonal: [NOT_ESTIMATED; COVARIANCE_STATES],
            diverged_reset: false,
        }
    }

    /// The navigation-frame acceleration, local gravity `gravity_m_s2` removed, of a body whose
    /// accelerometer reads `specific_force` at this estimate's attitude.
    pub fn set_acceleration_from(&mut self, specific_force: &Vector3<f64>, gravity_m_s2: f64) {
        self.acceleration = self.attitude * specific_force - Vector3::new(0.0, 0.0, gravity_m_s2);
    }

    /// Whether every number is finite (variances may be the negative "not estimated").
    pub fn is_finite(&self) -> bool {
        let q = self.attitude.quaternion().coords;
        q.iter()
            .chain(self.angular_rate.iter())
            .chain(self.acceleration.iter())
            .chain(self.velocity.iter().flat_map(|v| v.iter()))
            .chain(self.position.iter().flat_map(|v| v.iter()))
            .chain(self.covariance_diagonal.iter())
            .chain([self.euler.roll, self.euler.pitch, self.euler.yaw].iter())
            .all(|x| x.is_finite())
            && self.t_s.is_finite()
    }
}

//! The nominal (large-signal) state and its propagation by the IMU.
//!
//! The attitude is the body-to-ENU quaternion `q`; a body vector `x_b` is `q * x_b` in ENU. It is
//! advanced with the exact quaternion exponential of the bias-corrected rate, `q ← q ⊗
//! Exp((ω_m − b_g)·dt)`, so a constant rate is integrated without error at any step. Velocity and
//! position take the specific force rotated into ENU plus gravity `(0, 0, −g)`.

use nalgebra::{UnitQuaternion, Vector3};

use super::covariance::{CorrectedImu, ErrorVector};

/// The nominal state: attitude, velocity and position in ENU, and the two IMU biases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalState {
    /// Body (FLU) to navigation (ENU) rotation.
    pub attitude: UnitQuaternion<f64>,
    /// Velocity in ENU, m/s.
    pub velocity: Vector3<f64>,
    /// Position in ENU from the reference point, m.
    pub position: Vector3<f64>,
    /// Gyro bias, rad/s: the gyro reads the true rate plus this.
    pub gyro_bias: Vector3<f64>,
    /// Accelerometer bias, m/s²: the accelerometer reads the true specific force plus this.
    pub accel_bias: Vector3<f64>,
    /// The GNSS receiver's slowly changing position error, ENU, m: a fix reads the position
    /// plus this (relative to the first fix, which anchors the frame).
    pub gnss_bias: Vector3<f64>,
}

impl Default for NominalState {
    fn default() -> Self {
        Self {
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            position: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            gnss_bias: Vector3::zeros(),
        }
    }
}

impl NominalState {
    /// The IMU sample with the current bias estimates removed.
    pub fn correct(&self, gyro: &Vector3<f64>, accel: &Vector3<f64>) -> CorrectedImu {
        CorrectedImu {
            angular_rate: gyro - self.gyro_bias,
            specific_force: accel - self.accel_bias,
        }
    }

    /// Advances the state by `dt_s` with the corrected sample `imu` held over the step. The
    /// acceleration uses the attitude at the middle of the step, which keeps a steady turn's
    /// centripetal term unbiased.
    pub fn propagate(&mut self, dt_s: f64, imu: &CorrectedImu, gravity_m_s2: f64) {
        let half_turn = UnitQuaternion::from_scaled_axis(imu.angular_rate * (0.5 * dt_s));
        let middle = self.attitude * half_turn;
        let acceleration = middle * imu.specific_force + Vector3::new(0.0, 0.0, -gravity_m_s2);
        self.position += self.velocity * dt_s + acceleration * (0.5 * dt_s * dt_s);
        self.velocity += acceleration * dt_s;
        // Renormalised every step: the product of unit quaternions drifts off the unit sphere
        // by rounding, and the cost is one square root.
        self.attitude = UnitQuaternion::new_normalize((middle * half_turn).into_inner());
    }

    /// Folds an estimated error into the state: the attitude error is local (body frame), so it
    /// multiplies on the right, `q ← q ⊗ Exp(δθ)`; the rest adds.
    pub fn inject(&mut self, dx: &ErrorVector) {
        let dtheta = dx.fixed_rows::<3>(0).into_owned();
        self.attitude = UnitQuaternion::new_normalize(
            (self.attitude * UnitQuaternion::from_scaled_axis(dtheta)).into_inner(),
        );
        self.velocity += dx.fixed_rows::<3>(3);
        self.position += dx.fixed_rows::<3>(6);
        self.gyro_bias += dx.fixed_rows::<3>(9);
        self.accel_bias += dx.fixed_rows::<3>(12);
        self.gnss_bias += dx.fixed_rows::<3>(15);
    }

    /// Whether every number of the state is finite.
    pub fn is_finite(&self) -> bool {
        self.attitude.coords.iter().all(|v| v.is_finite())
            && [
                &self.velocity,
                &self.position,
                &self.gyro_bias,
                &self.accel_bias,
            ]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_rate_is_integrated_exactly() {
        let mut state = NominalState::default();
        let rate = Vector3::new(0.3, -0.2, 0.5);
        let imu = CorrectedImu {
            angular_rate: rate,
            specific_force: Vector3::zeros(),
        };
        for _ in 0..1000 {
            state.propagate(0.01, &imu, 0.0);
        }
        let expected = UnitQuaternion::from_scaled_axis(rate * 10.0);
        assert!(state.attitude.angle_to(&expected) < 1e-12);
    }

    #[test]
    fn at_rest_level_the_state_stays_put() {
        let mut state = NominalState::default();
        let imu = CorrectedImu {
            angular_rate: Vector3::zeros(),
            specific_force: Vector3::new(0.0, 0.0, 9.81),
        };
        for _ in 0..100 {
            state.propagate(0.01, &imu, 9.81);
        }
        assert!(state.velocity.norm() < 1e-12 && state.position.norm() < 1e-12);
    }

    #[test]
    fn a_forward_push_of_a_body_facing_north_moves_it_north() {
        let mut state = NominalState {
            attitude: UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            ..NominalState::default()
        };
        let imu = CorrectedImu {
            angular_rate: Vector3::zeros(),
            specific_force: Vector3::new(1.0, 0.0, 9.81),
        };
        for _ in 0..100 {
            state.propagate(0.01, &imu, 9.81);
        }
        assert!((state.velocity - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((state.position - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn injection_applies_the_attitude_error_in_the_body_frame() {
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0);
        let mut state = NominalState {
            attitude: yaw,
            ..NominalState::default()
        };
        let mut dx = ErrorVector::zeros();
        dx[0] = 0.1; // about the body's forward axis: a roll
        dx[7] = 2.0;
        state.inject(&dx);
        let (roll, pitch, y) = state.attitude.euler_angles();
        assert!((roll - 0.1).abs() < 1e-12 && pitch.abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        assert_eq!(state.position, Vector3::new(0.0, 2.0, 0.0));
    }
}

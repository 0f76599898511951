//! The ground truth of the simulated body at one instant.

use nalgebra::{UnitQuaternion, Vector3};

/// Where the body is, how it is turned and what its inertial sensors should read, at `t_s`
/// seconds after the motion epoch. Frames are those of `shm-types`: body FLU, navigation ENU,
/// attitude body → navigation, Z-Y-X Euler angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    pub t_s: f64,
    /// Rotation from body to navigation frame.
    pub attitude: UnitQuaternion<f64>,
    /// Roll φ, pitch θ, yaw ψ (Z-Y-X), rad.
    pub euler_rad: Vector3<f64>,
    /// Angular rate of the body, in the body frame, rad/s (the Earth's rotation is neglected).
    pub angular_rate_rad_s: Vector3<f64>,
    /// Specific force in the body frame, m/s²: `Rᵀ(a − g)` with g = (0, 0, −g) in ENU.
    pub specific_force_m_s2: Vector3<f64>,
    /// Acceleration in ENU, m/s².
    pub acceleration_m_s2: Vector3<f64>,
    /// Velocity in ENU, m/s.
    pub velocity_m_s: Vector3<f64>,
    /// Position in ENU from the start point, m.
    pub position_m: Vector3<f64>,
}

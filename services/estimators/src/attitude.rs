//! Attitude helpers shared by the estimators: tilt from gravity, heading from the magnetic field,
//! Euler-angle rates, and angle wrapping.

use nalgebra::{UnitQuaternion, Vector3};

/// Roll and pitch (rad) of a body at rest from its specific force `f` (body FLU; at rest and
/// level f = (0, 0, +g)). Returns `None` when `f` has no usable direction.
pub fn tilt_from_specific_force(f: &Vector3<f64>) -> Option<(f64, f64)> {
    let horizontal = (f.y * f.y + f.z * f.z).sqrt();
    // Written so that a NaN norm fails too.
    if !f.iter().all(|v| v.is_finite()) || f.norm() <= 1e-6 {
        return None;
    }
    let roll = f.y.atan2(f.z);
    let pitch = (-f.x).atan2(horizontal);
    Some((roll, pitch))
}

/// Yaw (rad, ENU: 0 = nose east, counter-clockwise positive) from a body-frame magnetic field
/// `m` and the body's roll and pitch: the field is rotated into the level frame, where the
/// horizontal part points north. Magnetic declination is not applied.
pub fn yaw_from_magnetic_field(m: &Vector3<f64>, roll: f64, pitch: f64) -> Option<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let level = UnitQuaternion::from_euler_angles(roll, pitch, 0.0) * m;
    if level.x.hypot(level.y) < 1e-9 {
        return None;
    }
    Some(level.x.atan2(level.y))
}

/// Z-Y-X Euler-angle rates (roll, pitch, yaw rates) from the body angular rate `w` (FLU).
/// Singular at pitch ±90°, where the rates are clamped through a bounded cos θ.
pub fn euler_rates(roll: f64, pitch: f64, w: &Vector3<f64>) -> Vector3<f64> {
    let (sr, cr) = roll.sin_cos();
    let cp = pitch.cos();
    let cp = if cp.abs() < 1e-6 {
        1e-6f64.copysign(cp)
    } else {
        cp
    };
    let tp = pitch.sin() / cp;
    Vector3::new(
        w.x + (w.y * sr + w.z * cr) * tp,
        w.y * cr - w.z * sr,
        (w.y * sr + w.z * cr) / cp,
    )
}

/// `angle` wrapped into (−π, π].
pub fn wrap_pi(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle % two_pi;
    if a <= -std::f64::consts::PI {
        a += two_pi;
    } else if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// The body-to-navigation quaternion of Z-Y-X Euler angles.
pub fn quaternion_from_euler(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn specific_force_at_rest(roll: f64, pitch: f64, yaw: f64) -> Vector3<f64> {
        quaternion_from_euler(roll, pitch, yaw).inverse() * Vector3::new(0.0, 0.0, 9.81)
    }

    #[test]
    fn tilt_recovers_roll_and_pitch_at_rest() {
        for &(r, p) in &[(0.0, 0.0), (0.3, -0.2), (-1.0, 0.5), (2.5, 1.2)] {
            let (roll, pitch) =
                tilt_from_specific_force(&specific_force_at_rest(r, p, 0.7)).unwrap();
            assert!(
                (roll - r).abs() < 1e-12 && (pitch - p).abs() < 1e-12,
                "{r} {p}"
            );
        }
        assert!(tilt_from_specific_force(&Vector3::zeros()).is_none());
        assert!(tilt_from_specific_force(&Vector3::new(f64::NAN, 0.0, 9.8)).is_none());
    }

    #[test]
    fn positive_pitch_is_nose_down_and_positive_roll_right_side_down() {
        // Nose down: the forward axis points partly down, against the upward specific force.
        let f = specific_force_at_rest(0.0, 0.2, 0.0);
        assert!(
            f.x < 0.0,
            "nose down: the forward axis reads a negative specific force"
        );
        let f = specific_force_at_rest(0.2, 0.0, 0.0);
        assert!(f.y > 0.0, "right side down: the left axis points up");
    }

    #[test]
    fn yaw_from_field_matches_the_body_heading() {
        // Earth field in ENU: north and down (Kyiv: 18.96 uT horizontal, 46.96 uT down).
        let field_n = Vector3::new(0.0, 18.964, -46.962);
        for &(r, p, y) in &[(0.0, 0.0, 0.0), (0.2, -0.1, 1.0), (-0.3, 0.25, -2.5)] {
            let m = quaternion_from_euler(r, p, y).inverse() * field_n;
            let yaw = yaw_from_magnetic_field(&m, r, p).unwrap();
            assert!(wrap_pi(yaw - y).abs() < 1e-12, "{y} vs {yaw}");
        }
    }

    #[test]
    fn euler_rates_invert_the_body_rate_relation() {
        let (r, p) = (0.3f64, -0.4f64);
        let rates = Vector3::new(0.1, -0.2, 0.05);
        // Body rate from Euler rates (Z-Y-X).
        let w = Vector3::new(
            rates.x - rates.z * p.sin(),
            rates.y * r.cos() + rates.z * r.sin() * p.cos(),
            -rates.y * r.sin() + rates.z * r.cos() * p.cos(),
        );
        assert!((euler_rates(r, p, &w) - rates).norm() < 1e-12);
    }

    #[test]
    fn wrapping_keeps_angles_in_range() {
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_pi(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}

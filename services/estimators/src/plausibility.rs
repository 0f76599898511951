//! Checks that keep impossible input out of the filters: non-finite numbers and values beyond
//! what the sensors can measure are rejected before any estimator sees them.

use nalgebra::Vector3;

/// Limits of plausible IMU input. Defaults are the limits table's ([`shm_types::rules`]): the
/// MPU-6050's widest ranges (±16 g, ±2000 °/s) with 10 % margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuLimits {
    pub max_specific_force_m_s2: f64,
    pub max_angular_rate_rad_s: f64,
}

impl Default for ImuLimits {
    fn default() -> Self {
        Self {
            max_specific_force_m_s2: shm_types::rules::SPECIFIC_FORCE_M_S2.plausible.high,
            max_angular_rate_rad_s: shm_types::rules::ANGULAR_RATE_RAD_S.plausible.high,
        }
    }
}

/// Whether every component is finite and within `limit` in magnitude.
pub fn within(v: &Vector3<f64>, limit: f64) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() <= limit)
}

impl ImuLimits {
    pub fn accepts(&self, specific_force: &Vector3<f64>, angular_rate: &Vector3<f64>) -> bool {
        within(specific_force, self.max_specific_force_m_s2)
            && within(angular_rate, self.max_angular_rate_rad_s)
    }
}

/// Earth's field is 25–65 µT; a reading beyond 10 times that is a fault, not a field.
pub const MAX_MAGNETIC_FIELD_UT: f64 = shm_types::rules::MAGNETIC_FIELD_UT.plausible.high;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_non_finite_and_out_of_range_input() {
        let limits = ImuLimits::default();
        let g = Vector3::new(0.0, 0.0, 9.81);
        assert!(limits.accepts(&g, &Vector3::zeros()));
        assert!(!limits.accepts(&Vector3::new(f64::NAN, 0.0, 9.81), &Vector3::zeros()));
        assert!(!limits.accepts(&g, &Vector3::new(0.0, f64::NEG_INFINITY, 0.0)));
        assert!(!limits.accepts(&Vector3::new(0.0, 0.0, 1e6), &Vector3::zeros()));
        assert!(!limits.accepts(&g, &Vector3::new(40.0, 0.0, 0.0)));
        assert!(within(
            &Vector3::new(50.0, -20.0, 0.0),
            MAX_MAGNETIC_FIELD_UT
        ));
    }
}

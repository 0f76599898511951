//! Sensor calibration models, dissertation §6.3.
//!
//! One linear model serves the accelerometer (eq. 6.2/6.3), the gyro with its g-sensitivity
//! (eq. 6.7) and the magnetometer with hard and soft iron (eq. 6.8/6.15):
//!
//! `U = K·x + U0 + B·a`
//!
//! U is the device's output in codes (LSB), x the true quantity in SI units, a the specific force
//! (only the gyro has a non-zero B, its "g-drift"). The simulator runs the model forwards to make
//! codes from the truth; the fusion daemon runs it backwards, `x = K⁻¹(U − U0 − B·a)`, so the
//! same numbers describe the sensor in both places.
//!
//! Drivers publish `U / lsb_per_unit` (the datasheet scale, "only convert units"); the model turns
//! that reading back into codes before correcting it.

pub mod seed;

use nalgebra::{Matrix3, Vector3};

/// A calibration model that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error("the scale matrix K is singular (determinant {determinant:e}); it cannot be inverted")]
    Singular { determinant: f64 },
    #[error("lsb_per_unit = {0} must be finite and non-zero")]
    BadScale(f64),
    #[error("a coefficient is not finite")]
    NotFinite,
}

/// `U = K·x + U0 + B·a`, with `K⁻¹` kept for the correction.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSensorModel {
    /// Scale factors and cross-axis terms, LSB per SI unit.
    k: Matrix3<f64>,
    k_inverse: Matrix3<f64>,
    /// Zero offset, LSB.
    u0: Vector3<f64>,
    /// Sensitivity to specific force, LSB per m/s² (gyro g-sensitivity; zero elsewhere).
    b: Matrix3<f64>,
    /// The nominal scale the driver divides codes by, LSB per SI unit.
    lsb_per_unit: f64,
}

impl LinearSensorModel {
    pub fn new(
        k: Matrix3<f64>,
        u0: Vector3<f64>,
        b: Matrix3<f64>,
        lsb_per_unit: f64,
    ) -> Result<Self, CalibrationError> {
        if !lsb_per_unit.is_finite() || lsb_per_unit == 0.0 {
            return Err(CalibrationError::BadScale(lsb_per_unit));
        }
        if k.iter()
            .chain(u0.iter())
            .chain(b.iter())
            .any(|c| !c.is_finite())
        {
            return Err(CalibrationError::NotFinite);
        }
        let k_inverse = k.try_inverse().ok_or(CalibrationError::Singular {
            determinant: k.determinant(),
        })?;
        Ok(Self {
            k,
            k_inverse,
            u0,
            b,
            lsb_per_unit,
        })
    }

    /// A model from row-major arrays, as the configuration holds them (`k[0] = [kx, kxy, kxz]`);
    /// a missing `b` is zero.
    pub fn from_rows(
        k: &[[f64; 3]; 3],
        u0: &[f64; 3],
        b: Option<&[[f64; 3]; 3]>,
        lsb_per_unit: f64,
    ) -> Result<Self, CalibrationError> {
        let matrix = |rows: &[[f64; 3]; 3]| Matrix3::from_fn(|i, j| rows[i][j]);
        Self::new(
            matrix(k),
            Vector3::from(*u0),
            b.map(matrix).unwrap_or_else(Matrix3::zeros),
            lsb_per_unit,
        )
    }

    /// The ideal sensor: codes are exactly `lsb_per_unit·x`, so correcting changes nothing.
    pub fn ideal(lsb_per_unit: f64) -> Result<Self, CalibrationError> {
        Self::new(
            Matrix3::identity() * lsb_per_unit,
            Vector3::zeros(),
            Matrix3::zeros(),
            lsb_per_unit,
        )
    }

    pub fn k(&self) -> &Matrix3<f64> {
        &self.k
    }

    /// `K⁻¹`, the matrix the dissertation calls Q (L5715).
    pub fn k_inverse(&self) -> &Matrix3<f64> {
        &self.k_inverse
    }

    pub fn u0(&self) -> &Vector3<f64> {
        &self.u0
    }

    pub fn b(&self) -> &Matrix3<f64> {
        &self.b
    }

    pub fn lsb_per_unit(&self) -> f64 {
        self.lsb_per_unit
    }

    /// The codes the sensor outputs for the true quantity `x` under specific force `a`.
    pub fn codes(&self, x: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
        self.k * x + self.u0 + self.b * a
    }

    /// The true quantity from the codes `u`: `K⁻¹(U − U0 − B·a)`.
    pub fn correct_codes(&self, u: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
        self.k_inverse * (u - self.u0 - self.b * a)
    }

    /// What a driver publishes for codes `u`.
    pub fn reading(&self, u: &Vector3<f64>) -> Vector3<f64> {
        u / self.lsb_per_unit
    }

    /// The true quantity from a driver's published reading.
    pub fn correct(&self, reading: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
        self.correct_codes(&(reading * self.lsb_per_unit), a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_model_changes_nothing() {
        let model = LinearSensorModel::ideal(131.0).unwrap();
        let x = Vector3::new(0.1, -0.2, 0.3);
        let reading = model.reading(&model.codes(&x, &Vector3::new(0.0, 0.0, 9.8)));
        assert!((model.correct(&reading, &Vector3::zeros()) - x).norm() < 1e-12);
    }

    #[test]
    fn correction_inverts_the_model() {
        let model = seed::gyro_mpu6050();
        let w = Vector3::new(0.3, -1.2, 2.0);
        let a = Vector3::new(0.5, -0.4, 9.7);
        let u = model.codes(&w, &a);
        assert!((model.correct_codes(&u, &a) - w).norm() < 1e-12);
    }

    #[test]
    fn rows_are_output_axes() {
        let k = [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let model = LinearSensorModel::from_rows(&k, &[1.0, 0.0, 0.0], None, 1.0).unwrap();
        // U_x = 1·x + 2·y + 1.
        let u = model.codes(&Vector3::new(1.0, 1.0, 0.0), &Vector3::zeros());
        assert_eq!(u, Vector3::new(4.0, 1.0, 0.0));
    }

    #[test]
    fn singular_and_bad_models_are_refused() {
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0);
        assert!(matches!(
            LinearSensorModel::new(singular, Vector3::zeros(), Matrix3::zeros(), 1.0),
            Err(CalibrationError::Singular { .. })
        ));
        assert_eq!(
            LinearSensorModel::ideal(0.0),
            Err(CalibrationError::BadScale(0.0))
        );
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(
            LinearSensorModel::new(Matrix3::identity(), nan, Matrix3::zeros(), 1.0),
            Err(CalibrationError::NotFinite)
        );
    }
}

//! The fusion process's sensor calibration: per sensor the dissertation's tables (`seed`) or the
//! linear model's numbers, kept plain (the fusion daemon builds its models from them).

use serde::Serialize;

/// Calibration of the fusion process's inputs; `None` means no correction.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CalibrationSettings {
    pub accel: Option<SensorCalibration>,
    pub gyro: Option<SensorCalibration>,
    pub mag: Option<SensorCalibration>,
}

impl CalibrationSettings {
    pub fn is_empty(&self) -> bool {
        self.accel.is_none() && self.gyro.is_none() && self.mag.is_none()
    }
}

/// One sensor's calibration.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorCalibration {
    /// The dissertation's tables for this sensor (`preset = "seed"`).
    Seed,
    Linear(LinearCalibration),
}

/// `U = K·x + U0 + B·a`, in codes (LSB); x in SI units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearCalibration {
    /// The nominal scale the driver divided the codes by, LSB per SI unit.
    pub lsb_per_unit: f64,
    /// Rows are output axes: `k[0] = [kx, kxy, kxz]`.
    pub k: [[f64; 3]; 3],
    pub u0: [f64; 3],
    /// Sensitivity to specific force, LSB per m/s² (gyro only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b: Option<[[f64; 3]; 3]>,
}

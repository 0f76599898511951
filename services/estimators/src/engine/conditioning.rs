//! What happens to an accepted sample before the estimators see it: the calibration models of
//! §6.3 turn readings into true quantities (the gyro's g-sensitivity is removed with the
//! calibrated specific force of the same sample), then the configured pre-filters (§5.2) may
//! replace or reject a value.

use crate::calibration::LinearSensorModel;

use super::sample::Sample;

/// Calibration models; a sensor without one is taken as already calibrated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Calibration {
    pub accelerometer: Option<LinearSensorModel>,
    pub gyro: Option<LinearSensorModel>,
    pub magnetometer: Option<LinearSensorModel>,
}

impl Calibration {
    /// `sample` with its readings corrected.
    pub fn apply(&self, sample: &Sample) -> Sample {
        let mut sample = *sample;
        match &mut sample {
            Sample::Imu(imu) => {
                let zero = nalgebra::Vector3::zeros();
                if let Some(model) = &self.accelerometer {
                    imu.specific_force = model.correct(&imu.specific_force, &zero);
                }
                if let Some(model) = &self.gyro {
                    imu.angular_rate = model.correct(&imu.angular_rate, &imu.specific_force);
                }
            }
            Sample::Magnetometer(mag) => {
                if let Some(model) = &self.magnetometer {
                    mag.field_ut = model.correct(&mag.field_ut, &nalgebra::Vector3::zeros());
                }
            }
            _ => {}
        }
        sample
    }
}

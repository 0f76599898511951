//! A three-axis sensor (accelerometer, gyro, magnetometer): the device's deterministic errors
//! through the calibration model of §6.3, `U = K·(x + e) + U0 + B·a`, then saturation and
//! quantisation to the device's LSB.
//!
//! K carries the scale factors and cross-axis terms (misalignment), U0 the bias (or the hard
//! iron, for the magnetometer, whose K is the soft iron), B the gyro's g-sensitivity (eq. 6.7).
//! The random error e of [`crate::noise`] enters before K, as in (3.15): ũ = K̃(M·n + δa).
//! With `device_errors` off, K is the datasheet scale and U0, B are zero: the codes are the
//! nominal conversion of the true value plus its random error.

use nalgebra::Vector3;
use rand::Rng;
use shmfusion_estimators::calibration::LinearSensorModel;

use crate::noise::{AxisNoise, NoiseFigures};

/// What a three-axis sensor is.
#[derive(Debug, Clone, PartialEq)]
pub struct TriaxialSettings {
    /// The device's deterministic errors, in codes (the dissertation's calibration tables).
    pub device: LinearSensorModel,
    /// Random errors per axis, in the SI unit.
    pub noise: [NoiseFigures; 3],
    /// Round codes to whole LSBs (a digital device). Off for analogue sensors.
    pub quantize: bool,
    /// Smallest and largest code the device outputs (saturation).
    pub code_range: (f64, f64),
    /// Temperature at which the bias is specified, °C.
    pub reference_temperature_c: f64,
}

/// One running three-axis sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Triaxial {
    model: LinearSensorModel,
    axes: [AxisNoise; 3],
    quantize: bool,
    code_range: (f64, f64),
    reference_temperature_c: f64,
}

impl Triaxial {
    /// Draws the run's constants from `rng`. `device_errors` selects the calibration-table model
    /// or the ideal one of the same nominal scale.
    pub fn new(settings: &TriaxialSettings, device_errors: bool, rng: &mut impl Rng) -> Self {
        let model = if device_errors {
            settings.device.clone()
        } else {
            LinearSensorModel::ideal(settings.device.lsb_per_unit())
                .expect("a valid model has a valid nominal scale")
        };
        Self {
            model,
            axes: settings.noise.map(|figures| AxisNoise::new(figures, rng)),
            quantize: settings.quantize,
            code_range: settings.code_range,
            reference_temperature_c: settings.reference_temperature_c,
        }
    }

    /// The model in use (what a calibration would have to undo).
    pub fn model(&self) -> &LinearSensorModel {
        &self.model
    }

    /// The reading (codes / nominal LSB per unit, what a driver publishes) for the true value
    /// `x` under specific force `specific_force`, at die temperature `temperature_c`, `dt`
    /// seconds after the previous sample.
    pub fn measure(
        &mut self,
        x: &Vector3<f64>,
        specific_force: &Vector3<f64>,
        temperature_c: f64,
        dt: f64,
        rng: &mut impl Rng,
    ) -> Vector3<f64> {
        let delta_t = temperature_c - self.reference_temperature_c;
        let error = Vector3::from_fn(|i, _| self.axes[i].step(dt, delta_t, rng));
        let (low, high) = self.code_range;
        let scaled = Vector3::from_fn(|i, _| x[i] * (1.0 + self.axes[i].scale_error()));
        let codes = self
            .model
            .codes(&(scaled + error), specific_force)
            .map(|u| {
                let u = u.clamp(low, high);
                if self.quantize {
                    u.round()
                } else {
                    u
                }
            });
        self.model.reading(&codes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use shmfusion_estimators::calibration::seed;

    fn noiseless(device: LinearSensorModel) -> TriaxialSettings {
        TriaxialSettings {
            device,
            noise: [NoiseFigures::default(); 3],
            quantize: false,
            code_range: (f64::MIN, f64::MAX),
            reference_temperature_c: 25.0,
        }
    }

    /// The calibration the fusion daemon applies with the same table undoes the device errors.
    #[test]
    fn the_seed_calibration_undoes_the_device_errors() {
        let mut rng = stream(1, "t");
        let mut gyro = Triaxial::new(&noiseless(seed::gyro_mpu6050()), true, &mut rng);
        let w = Vector3::new(0.2, -0.5, 1.0);
        let a = Vector3::new(0.3, -0.2, 9.8);
        let reading = gyro.measure(&w, &a, 25.0, 0.01, &mut rng);
        assert!((reading - w).norm() > 0.01, "the device errors are visible");
        let corrected = seed::gyro_mpu6050().correct(&reading, &a);
        assert!((corrected - w).norm() < 1e-12, "{corrected}");
    }

    #[test]
    fn quantisation_and_saturation_follow_the_codes() {
        let mut settings = noiseless(LinearSensorModel::ideal(10.0).unwrap());
        settings.quantize = true;
        settings.code_range = (-100.0, 100.0);
        let mut rng = stream(1, "t");
        let mut sensor = Triaxial::new(&settings, true, &mut rng);
        let r = sensor.measure(
            &Vector3::new(1.234, -50.0, 0.05),
            &Vector3::zeros(),
            25.0,
            0.01,
            &mut rng,
        );
        assert_eq!(r, Vector3::new(1.2, -10.0, 0.1));
    }
}

//! The simulated magnetometer: Earth's field seen through the hard- and soft-iron model (6.15).

use nalgebra::Vector3;
use rand_chacha::ChaCha20Rng;
use shm_types::MagSample;

use crate::environment;
use crate::triaxial::{Triaxial, TriaxialSettings};
use crate::truth::Truth;

/// One running magnetometer.
#[derive(Debug, Clone)]
pub struct MagnetometerSim {
    sensor: Triaxial,
    rng: ChaCha20Rng,
}

impl MagnetometerSim {
    pub fn new(settings: TriaxialSettings, device_errors: bool, mut rng: ChaCha20Rng) -> Self {
        Self {
            sensor: Triaxial::new(&settings, device_errors, &mut rng),
            rng,
        }
    }

    pub fn sensor(&self) -> &Triaxial {
        &self.sensor
    }

    /// The field, µT, in the body frame at `truth`.
    pub fn sample(&mut self, truth: &Truth, dt: f64) -> MagSample {
        let field = truth.attitude.inverse() * environment::earth_field();
        let temperature_c = environment::air(truth.t_s).temperature_c;
        let reading =
            self.sensor
                .measure(&field, &Vector3::zeros(), temperature_c, dt, &mut self.rng);
        MagSample {
            field_ut: reading.into(),
            ..Default::default()
        }
    }
}

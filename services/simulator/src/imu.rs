//! The simulated IMU: an accelerometer and a gyro on one die, and the die's thermometer.

use nalgebra::Vector3;
use rand_chacha::ChaCha20Rng;
use shm_types::ImuSample;

use crate::environment;
use crate::noise::normal;
use crate::triaxial::{Triaxial, TriaxialSettings};
use crate::truth::Truth;

/// What an IMU is.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuSettings {
    pub accel: TriaxialSettings,
    pub gyro: TriaxialSettings,
    /// How much warmer than the air the die runs, °C.
    pub die_warmup_c: f64,
    /// Resolution of the die thermometer, °C.
    pub temperature_resolution_c: f64,
    /// Noise of the die thermometer per sample, °C.
    pub temperature_noise_c: f64,
    /// When set, the packets come at random intervals uniform in (min, max) s instead of the
    /// configured rate: a microcontroller loop whose duration varies (the dissertation's
    /// device, 35–70 Hz, L6133). The samples are still instantaneous readings.
    pub packet_interval_s: Option<(f64, f64)>,
}

/// One running IMU.
#[derive(Debug, Clone)]
pub struct ImuSim {
    settings: ImuSettings,
    accel: Triaxial,
    gyro: Triaxial,
    rng: ChaCha20Rng,
}

impl ImuSim {
    pub fn new(settings: ImuSettings, device_errors: bool, mut rng: ChaCha20Rng) -> Self {
        let accel = Triaxial::new(&settings.accel, device_errors, &mut rng);
        let gyro = Triaxial::new(&settings.gyro, device_errors, &mut rng);
        Self {
            settings,
            accel,
            gyro,
            rng,
        }
    }

    pub fn accel(&self) -> &Triaxial {
        &self.accel
    }

    pub fn gyro(&self) -> &Triaxial {
        &self.gyro
    }

    /// What the IMU reads at `truth`, `dt` seconds after its previous sample.
    pub fn sample(&mut self, truth: &Truth, dt: f64) -> ImuSample {
        let die_c = environment::air(truth.t_s).temperature_c + self.settings.die_warmup_c;
        let f = &truth.specific_force_m_s2;
        let specific_force = self
            .accel
            .measure(f, &Vector3::zeros(), die_c, dt, &mut self.rng);
        let angular_rate =
            self.gyro
                .measure(&truth.angular_rate_rad_s, f, die_c, dt, &mut self.rng);
        let step = self.settings.temperature_resolution_c;
        let reading = die_c + self.settings.temperature_noise_c * normal(&mut self.rng);
        ImuSample {
            specific_force_m_s2: specific_force.into(),
            angular_rate_rad_s: angular_rate.into(),
            temperature_c: if step > 0.0 {
                (reading / step).round() * step
            } else {
                reading
            },
            ..Default::default()
        }
    }
}

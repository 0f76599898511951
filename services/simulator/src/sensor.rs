//! Any simulated sensor, behind one type: what the offline simulation and the drivers build
//! from a preset.

use shm_types::{SensorPayload, SensorSample};

use crate::climate::ClimateSim;
use crate::gnss::GnssSim;
use crate::imu::ImuSim;
use crate::magnetometer::MagnetometerSim;
use crate::odometry::OdometrySim;
use crate::presets::SensorSettings;
use crate::ranger::RangerSim;
use crate::rng::stream;
use crate::truth::Truth;

/// One running sensor of any kind.
#[derive(Debug, Clone)]
// One value per sensor process, never in bulk: boxing the large variant would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum SimSensor {
    Imu(ImuSim),
    Magnetometer(MagnetometerSim),
    Climate(ClimateSim),
    Ultrasonic(RangerSim),
    Gnss(GnssSim),
    Odometry(OdometrySim),
}

impl SimSensor {
    /// The sensor `settings` describe, drawing from the random stream of `name` under `seed`.
    /// `device_errors` applies the deterministic calibration errors (IMU and magnetometer).
    pub fn new(settings: SensorSettings, name: &str, seed: u64, device_errors: bool) -> Self {
        let rng = stream(seed, name);
        match settings {
            SensorSettings::Imu(s) => SimSensor::Imu(ImuSim::new(s, device_errors, rng)),
            SensorSettings::Magnetometer(s) => {
                SimSensor::Magnetometer(MagnetometerSim::new(s, device_errors, rng))
            }
            SensorSettings::Climate(s) => SimSensor::Climate(ClimateSim::new(s, rng)),
            SensorSettings::Ultrasonic(s) => SimSensor::Ultrasonic(RangerSim::new(s, rng)),
            SensorSettings::Gnss(s) => SimSensor::Gnss(GnssSim::new(s, rng)),
            SensorSettings::Odometry(s) => SimSensor::Odometry(OdometrySim::new(s, rng)),
        }
    }

    /// What the sensor reads at `truth`, `dt` seconds after its previous sample.
    pub fn sample(&mut self, truth: &Truth, dt: f64) -> SensorSample {
        match self {
            SimSensor::Imu(s) => s.sample(truth, dt).into_sample(),
            SimSensor::Magnetometer(s) => s.sample(truth, dt).into_sample(),
            SimSensor::Climate(s) => s.sample(truth, dt).into_sample(),
            SimSensor::Ultrasonic(s) => s.sample(truth, dt).into_sample(),
            SimSensor::Gnss(s) => s.sample(truth, dt).into_sample(),
            SimSensor::Odometry(s) => s.sample(truth, dt).into_sample(),
        }
    }
}

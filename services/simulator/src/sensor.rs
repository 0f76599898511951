//! Any simulated sensor, behind one type: what the offline simulation and the drivers build
//! from a preset.

use shm_types::{
    Channel, ClimateSample, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample,
};

use crate::climate::ClimateSim;
use crate::gnss::GnssSim;
use crate::imu::ImuSim;
use crate::magnetometer::MagnetometerSim;
use crate::odometry::OdometrySim;
use crate::presets::SensorSettings;
use crate::ranger::RangerSim;
use crate::rng::stream;
use crate::truth::Truth;

/// One sample of any sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    Imu(ImuSample),
    Magnetometer(MagSample),
    Climate(ClimateSample),
    Ultrasonic(RangeSample),
    Gnss(GnssFix),
    Odometry(OdometrySample),
}

impl Measurement {
    pub fn channel(&self) -> Channel {
        match self {
            Measurement::Imu(_) => Channel::Imu,
            Measurement::Magnetometer(_) => Channel::Magnetometer,
            Measurement::Climate(_) => Channel::Climate,
            Measurement::Ultrasonic(_) => Channel::Ultrasonic,
            Measurement::Gnss(_) => Channel::Gnss,
            Measurement::Odometry(_) => Channel::Odometry,
        }
    }

    pub fn header_mut(&mut self) -> &mut shm_types::Header {
        match self {
            Measurement::Imu(s) => &mut s.header,
            Measurement::Magnetometer(s) => &mut s.header,
            Measurement::Climate(s) => &mut s.header,
            Measurement::Ultrasonic(s) => &mut s.header,
            Measurement::Gnss(s) => &mut s.header,
            Measurement::Odometry(s) => &mut s.header,
        }
    }
}

/// A payload that a [`Measurement`] may hold.
pub trait FromMeasurement: Sized {
    /// The payload, when `m` is of this type.
    fn from_measurement(m: Measurement) -> Option<Self>;
}

macro_rules! from_measurement {
    ($($ty:ty => $variant:ident),* $(,)?) => {
        $(impl FromMeasurement for $ty {
            fn from_measurement(m: Measurement) -> Option<Self> {
                match m {
                    Measurement::$variant(sample) => Some(sample),
                    _ => None,
                }
            }
        })*
    };
}

from_measurement! {
    ImuSample => Imu,
    MagSample => Magnetometer,
    ClimateSample => Climate,
    RangeSample => Ultrasonic,
    GnssFix => Gnss,
    OdometrySample => Odometry,
}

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

    pub fn channel(&self) -> Channel {
        match self {
            SimSensor::Imu(_) => Channel::Imu,
            SimSensor::Magnetometer(_) => Channel::Magnetometer,
            SimSensor::Climate(_) => Channel::Climate,
            SimSensor::Ultrasonic(_) => Channel::Ultrasonic,
            SimSensor::Gnss(_) => Channel::Gnss,
            SimSensor::Odometry(_) => Channel::Odometry,
        }
    }

    /// What the sensor reads at `truth`, `dt` seconds after its previous sample.
    pub fn sample(&mut self, truth: &Truth, dt: f64) -> Measurement {
        match self {
            SimSensor::Imu(s) => Measurement::Imu(s.sample(truth, dt)),
            SimSensor::Magnetometer(s) => Measurement::Magnetometer(s.sample(truth, dt)),
            SimSensor::Climate(s) => Measurement::Climate(s.sample(truth, dt)),
            SimSensor::Ultrasonic(s) => Measurement::Ultrasonic(s.sample(truth, dt)),
            SimSensor::Gnss(s) => Measurement::Gnss(s.sample(truth, dt)),
            SimSensor::Odometry(s) => Measurement::Odometry(s.sample(truth, dt)),
        }
    }
}

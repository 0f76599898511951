//! The named sensors of the dissertation, with its figures (digest errors-allan.md §5,
//! fusion-lns.md §5, motion-ultrasonic.md §3, rates-gnss.md §3). Where the dissertation gives
//! no figure, the value comes from the device's datasheet or is zero, and the comment says so.

use std::f64::consts::PI;

use shm_types::{Channel, SensorKind};
use shmfusion_estimators::calibration::{seed, LinearSensorModel};
use shmfusion_estimators::STANDARD_GRAVITY;

use crate::climate::{ClimateChannel, ClimateSettings};
use crate::environment::NOMINAL_PRESSURE_PA;
use crate::gnss::{GnssSettings, Outages};
use crate::imu::ImuSettings;
use crate::noise::NoiseFigures;
use crate::odometry::OdometrySettings;
use crate::ranger::RangerSettings;
use crate::triaxial::TriaxialSettings;

const DEG: f64 = PI / 180.0;

/// Correlation time of the bias-instability Markov process, s. The dissertation fits no τ_C;
/// Gemini's Allan curve is flat over 40–400 s (L3024–3046), and a Markov hump peaks at
/// τ_C/0.529, so τ_C = 67 s centres the hump at 126 s, the geometric middle of that window.
pub const BIAS_CORRELATION_S: f64 = 67.0;

/// A named sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// InvenSense MPU-6050 accelerometer and gyro (±2 g, ±250 °/s).
    Mpu6050,
    /// Silicon Sensing Gemini CAS211/291 accelerometer with the MPU-6050's gyro.
    Gemini,
    /// The dissertation's experimental device: an MPU-6050 after the §6.3 calibration, with
    /// the residual errors its own check tables show, read by a microcontroller loop at
    /// 35–70 Hz.
    Mpu6050Seed,
    /// Honeywell HMC5883L magnetometer (gain 1).
    Hmc5883l,
    /// Bosch BME280 temperature, pressure and humidity.
    Bme280,
    /// The dissertation's 40 kHz pulse locator (MuRata MA40B8S/R, 1 µs 16-bit counter).
    Ma40b8,
    /// A single-frequency GNSS receiver with the §2.3 error budget.
    GnssL1,
    /// Quadrature encoders (1024 counts per revolution) on the two drive wheels of a small
    /// differential-drive robot (§1.2.3).
    Encoders,
}

/// The settings of any simulated sensor.
#[derive(Debug, Clone, PartialEq)]
// One value per sensor process, never in bulk: boxing the large variant would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum SensorSettings {
    Imu(ImuSettings),
    Magnetometer(TriaxialSettings),
    Climate(ClimateSettings),
    Ultrasonic(RangerSettings),
    Gnss(GnssSettings),
    Odometry(OdometrySettings),
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::Mpu6050 => "mpu6050",
            Preset::Gemini => "gemini",
            Preset::Mpu6050Seed => "mpu6050-seed",
            Preset::Hmc5883l => "hmc5883l",
            Preset::Bme280 => "bme280",
            Preset::Ma40b8 => "ma40b8",
            Preset::GnssL1 => "gnss-l1",
            Preset::Encoders => "encoders",
        }
    }

    pub fn all() -> [Preset; 8] {
        [
            Preset::Mpu6050,
            Preset::Gemini,
            Preset::Mpu6050Seed,
            Preset::Hmc5883l,
            Preset::Bme280,
            Preset::Ma40b8,
            Preset::GnssL1,
            Preset::Encoders,
        ]
    }

    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::all().into_iter().find(|p| p.name() == name)
    }

    /// The channel a sensor of this preset publishes on.
    pub fn channel(self) -> Channel {
        match self {
            Preset::Mpu6050 | Preset::Gemini | Preset::Mpu6050Seed => {
                Channel::Sensor(SensorKind::Imu)
            }
            Preset::Hmc5883l => Channel::Sensor(SensorKind::Magnetometer),
            Preset::Bme280 => Channel::Sensor(SensorKind::Climate),
            Preset::Ma40b8 => Channel::Sensor(SensorKind::Ultrasonic),
            Preset::GnssL1 => Channel::Sensor(SensorKind::Gnss),
            Preset::Encoders => Channel::Sensor(SensorKind::Odometry),
        }
    }

    /// The presets of a channel, for error messages.
    pub fn names_for(channel: Channel) -> Vec<&'static str> {
        Preset::all()
            .into_iter()
            .filter(|p| p.channel() == channel)
            .map(Preset::name)
            .collect()
    }

    /// The default sensor of a channel; `None` for channels that are not sensors.
    pub fn default_for(channel: Channel) -> Option<Preset> {
        Preset::all().into_iter().find(|p| p.channel() == channel)
    }

    pub fn settings(self) -> SensorSettings {
        match self {
            Preset::Mpu6050 => SensorSettings::Imu(mpu6050()),
            Preset::Gemini => SensorSettings::Imu(ImuSettings {
                accel: gemini_accel(),
                ..mpu6050()
            }),
            Preset::Mpu6050Seed => SensorSettings::Imu(mpu6050_seed()),
            Preset::Hmc5883l => SensorSettings::Magnetometer(hmc5883l()),
            Preset::Bme280 => SensorSettings::Climate(bme280()),
            Preset::Ma40b8 => SensorSettings::Ultrasonic(ma40b8()),
            Preset::GnssL1 => SensorSettings::Gnss(gnss_l1()),
            Preset::Encoders => SensorSettings::Odometry(encoders()),
        }
    }
}

/// A 16-bit device's codes.
const I16_RANGE: (f64, f64) = (-32768.0, 32767.0);

/// MPU-6050 (§6.3). Accelerometer: Table 6.4 calibration; its noise density is the datasheet's
/// 400 µg/√Hz (the dissertation measured none); bias instability and random walk are those the
/// dissertation measured on a MEMS accelerometer (Gemini, Table 3.2 means), for want of MPU
/// figures. Gyro: the corrected Т.1 regression with Table 6.7 offsets and g-sensitivity; the
/// measured ARW N and bias instability B per axis of §6.3.5 (L5921–5931); no rate random walk
/// was visible in the 1 h record. Turn-on biases are the residuals left after the seed's
/// calibration: about 0.01 °/s at rest in Table 6.8, 0.005 m/s² level in Table 6.5. The
/// dissertation gives no temperature coefficients (Appendix В item 7), so they are zero here.
pub fn mpu6050() -> ImuSettings {
    let accel_density = 400e-6 * STANDARD_GRAVITY;
    let gemini = gemini_figures();
    let accel_noise = gemini.map(|g| NoiseFigures {
        white_density: accel_density,
        turn_on_bias_sigma: seed::ACCEL_RESIDUAL_BIAS_M_S2,
        ..g
    });
    let gyro_n = [0.009145, 0.009997, 0.009533];
    let gyro_b = [0.00239, 0.001277, 0.002449];
    let gyro_noise = std::array::from_fn(|i| NoiseFigures {
        white_density: gyro_n[i] * DEG,
        bias_instability: gyro_b[i] * DEG,
        bias_correlation_s: BIAS_CORRELATION_S,
        random_walk: 0.0,
        turn_on_bias_sigma: 0.01 * DEG,
        temperature_coefficient_sigma: 0.0,
        scale_factor_sigma: 0.0,
    });
    ImuSettings {
        accel: TriaxialSettings {
            device: seed::accel_mpu6050(),
            noise: accel_noise,
            quantize: true,
            code_range: I16_RANGE,
            reference_temperature_c: 25.0,
        },
        gyro: TriaxialSettings {
            device: seed::gyro_mpu6050(),
            noise: gyro_noise,
            quantize: true,
            code_range: I16_RANGE,
            reference_temperature_c: 25.0,
        },
        // Datasheet: the die thermometer reads in 1/340 °C steps; the die runs a few °C warm.
        die_warmup_c: 5.0,
        temperature_resolution_c: 1.0 / 340.0,
        temperature_noise_c: 0.02,
        packet_interval_s: None,
    }
}

/// The dissertation's experimental device (§6.3–6.5): the MPU-6050 as its calibration left it,
/// sampled as its firmware sampled it. From the seed's own check tables (digest fusion-lns.md
/// §5, §6):
///
/// * packets every 1/70 to 1/35 s (the loop rate "35–70 Hz", L6133), uniformly;
/// * gyro: ARW and bias instability of the Allan run (§6.3.5, as `mpu6050`); the turn-on bias
///   left at rest by the calibration, Table 6.8's zero-rate row (0.0136, 0.0037, 0.0074 °/s:
///   0.01 °/s per axis); a scale residual of 0.2 % (the RMS of Table 6.8's Δ/ω over ±20–150 °/s);
/// * accelerometer: the datasheet's 400 µg/√Hz (the seed measured none); the calibrated
///   offsets of Table 6.5's level row (0.0042, 0.0018 and 0.0074 m/s²: 0.005 per axis);
///   a scale residual of 0.5 % (Table 6.5's 30° and 60° rows: a_y 1.4 % and 0.4 % short of
///   g·sin θ).
///
/// The residuals are drawn per run (turn-on bias, and the scale factor's deviation through the
/// temperature-free device model), not fixed, so seeds differ as devices do.
pub fn mpu6050_seed() -> ImuSettings {
    let mut settings = mpu6050();
    let scale = |triaxial: &mut TriaxialSettings, sigma: f64| {
        for noise in &mut triaxial.noise {
            noise.scale_factor_sigma = sigma;
        }
    };
    scale(&mut settings.gyro, 0.002);
    scale(&mut settings.accel, 0.005);
    settings.packet_interval_s = Some((1.0 / 70.0, 1.0 / 35.0));
    settings
}

/// Gemini CAS211/291, Table 3.2 means per axis: K [m/s²/√s], B [m/s²], N [m/s/√s].
fn gemini_figures() -> [NoiseFigures; 3] {
    let k = [6.5381e-6, 8.0931e-6, 8.1661e-6];
    let b = [4.4749e-4, 4.6045e-4, 4.6954e-4];
    let n = [10.5398e-4, 10.7185e-4, 17.3839e-4];
    std::array::from_fn(|i| NoiseFigures {
        white_density: n[i],
        bias_instability: b[i],
        bias_correlation_s: BIAS_CORRELATION_S,
        random_walk: k[i],
        turn_on_bias_sigma: 0.0,
        temperature_coefficient_sigma: 0.0,
        scale_factor_sigma: 0.0,
    })
}

/// The Gemini is analogue and the dissertation gives no calibration table or ADC for it, so its
/// device model is ideal and its output unquantised: only its random errors are simulated.
fn gemini_accel() -> TriaxialSettings {
    TriaxialSettings {
        device: LinearSensorModel::ideal(1.0).expect("1 is a valid scale"),
        noise: gemini_figures(),
        quantize: false,
        code_range: (f64::MIN, f64::MAX),
        reference_temperature_c: 25.0,
    }
}

/// HMC5883L: Table 6.10 hard and soft iron (6.15), 12-bit codes. The noise is the datasheet's
/// 2 mG (0.2 µT) floor at 75 Hz, as a density 0.2/√75 µT/√Hz.
pub fn hmc5883l() -> TriaxialSettings {
    let white = NoiseFigures {
        white_density: 0.2 / 75f64.sqrt(),
        ..Default::default()
    };
    TriaxialSettings {
        device: seed::mag_hmc5883l(),
        noise: [white; 3],
        quantize: true,
        code_range: (-2048.0, 2047.0),
        reference_temperature_c: 25.0,
    }
}

/// BME280 (§3.4 of the ultrasonic digest): maximum errors ±0.5 °C, ±1 % of pressure, ±1 % RH,
/// taken as 3σ of a per-run offset; response time 1 s (temperature and humidity). Noise and
/// resolution from the datasheet (0.005 °C, 1.3 Pa, 0.02 % RMS; 0.01 °C, 0.18 Pa, 0.008 %).
pub fn bme280() -> ClimateSettings {
    let channel = |offset: f64, noise: f64, resolution: f64, response_s: f64| ClimateChannel {
        noise: NoiseFigures {
            white_density: noise,
            turn_on_bias_sigma: offset / 3.0,
            ..Default::default()
        },
        resolution,
        response_s,
    };
    ClimateSettings {
        channels: [
            channel(0.5, 0.005, 0.01, 1.0),
            channel(0.01 * NOMINAL_PRESSURE_PA, 1.3, 0.18, 0.0),
            channel(1.0, 0.02, 0.008, 1.0),
        ],
    }
}

/// The 40 kHz ranger: 1 µs 16-bit counter (L2146), range 0.08 m (bench minimum, Table 6.1) to
/// 6 m (practical maximum, L2154), echo-detection error 1.5 mm (bench resolution on glass and
/// brick, Table 6.1). The dissertation reports no dropout rate; 1 % lost echoes is our setting.
pub fn ma40b8() -> RangerSettings {
    RangerSettings {
        counter_period_s: 1e-6,
        counter_bits: 16,
        assumed_speed_of_sound_m_s: crate::environment::nominal_speed_of_sound(),
        min_range_m: 0.08,
        max_range_m: 6.0,
        distance_noise_m: 1.5e-3,
        dropout_probability: 0.01,
    }
}

/// The §2.3 budget: 6.3 m pseudorange and 0.09 m/s pseudo-velocity (Table 2.1 totals), per axis
/// at unit DOP. Not in the dissertation: the 100 s correlation of the position error, nine
/// satellites, and a 10 s outage every 5 minutes from 2 minutes on.
pub fn gnss_l1() -> GnssSettings {
    GnssSettings {
        position_sigma_m: [6.3; 3],
        position_correlation_s: 100.0,
        velocity_sigma_m_s: 0.09,
        satellites: 9,
        outages: Some(Outages {
            first_s: 120.0,
            period_s: 300.0,
            duration_s: 10.0,
        }),
    }
}

/// Wheel encoders of a small robot. Not in the dissertation (§1.2.3 names odometry without
/// figures): each wheel's rolling radius is within 0.1 % (one sigma) of the nominal one after a
/// calibration run, the track within 0.5 % (the contact patches have width), and each wheel's
/// rim speed slips by 0.5 % (one sigma, per sample) on a hard floor.
pub fn encoders() -> OdometrySettings {
    OdometrySettings {
        wheels: shmfusion_formats::Wheels::default(),
        radius_error_sigma: 1e-3,
        track_error_sigma: 5e-3,
        slip_sigma: 5e-3,
    }
}

/// Each sensor's settings default to the dissertation's device of that kind.
impl Default for ImuSettings {
    fn default() -> Self {
        mpu6050()
    }
}

impl Default for ClimateSettings {
    fn default() -> Self {
        bme280()
    }
}

impl Default for RangerSettings {
    fn default() -> Self {
        ma40b8()
    }
}

impl Default for GnssSettings {
    fn default() -> Self {
        gnss_l1()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_has_a_sensor_channel_and_a_name() {
        for p in Preset::all() {
            assert_eq!(Preset::from_name(p.name()), Some(p));
            let matches = matches!(
                (p.channel(), p.settings()),
                (Channel::Sensor(SensorKind::Imu), SensorSettings::Imu(_))
                    | (
                        Channel::Sensor(SensorKind::Magnetometer),
                        SensorSettings::Magnetometer(_)
                    )
                    | (
                        Channel::Sensor(SensorKind::Climate),
                        SensorSettings::Climate(_)
                    )
                    | (
                        Channel::Sensor(SensorKind::Ultrasonic),
                        SensorSettings::Ultrasonic(_)
                    )
                    | (Channel::Sensor(SensorKind::Gnss), SensorSettings::Gnss(_))
                    | (
                        Channel::Sensor(SensorKind::Odometry),
                        SensorSettings::Odometry(_)
                    )
            );
            assert!(matches, "{p:?}");
        }
        assert_eq!(
            Preset::default_for(Channel::Sensor(SensorKind::Imu)),
            Some(Preset::Mpu6050)
        );
        assert_eq!(Preset::default_for(Channel::Fused), None);
    }
}

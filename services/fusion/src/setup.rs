//! The engine a configuration describes: the estimators of a fusion process, with the
//! staleness limits of the configured sensors.

use shmfusion_config::{
    ChannelFilter, Config, EstimatorMethod, Extrapolation, FusionSettings,
    LnsModel as LnsModelName, PrefilterConfig, SensorCalibration,
};
use shmfusion_estimators::calibration::{seed, CalibrationError, LinearSensorModel};
use shmfusion_estimators::complementary::filtered_sigma;
use shmfusion_estimators::engine::{
    stale_after_s, Calibration, ComplementaryConfig, EngineSettings, EstimatorSpec, Method,
    PrefilterSettings,
};
use shmfusion_estimators::error_state::ErrorStateSettings;
use shmfusion_estimators::gravity_kf::GravityKfSettings;
use shmfusion_estimators::lns::ground::GroundLnsSettings;
use shmfusion_estimators::lns::{LnsModel, LnsSettings};
use shmfusion_estimators::mekf::MekfSettings;
use shmfusion_estimators::prefilter::{
    DiagnosticSettings, Extrapolation as FilterExtrapolation, PrefilterSettings as Filter,
};

/// A calibration the configuration holds that cannot be used (the config crate refuses
/// singular and non-finite models, so only a hand-built configuration gets here).
#[derive(Debug, thiserror::Error)]
#[error("{origin}: {sensor} calibration: {source}")]
pub struct SetupError {
    origin: String,
    sensor: &'static str,
    source: CalibrationError,
}

/// The engine settings of fusion process `fusion` of `config`.
pub fn engine_settings(
    config: &Config,
    fusion: &FusionSettings,
) -> Result<EngineSettings, SetupError> {
    let model = |sensor: &'static str,
                 configured: &Option<SensorCalibration>,
                 seed: fn() -> LinearSensorModel| {
        let model = match configured {
            None => return Ok(None),
            Some(SensorCalibration::Seed) => Ok(seed()),
            Some(SensorCalibration::Linear(c)) => {
                LinearSensorModel::from_rows(&c.k, &c.u0, c.b.as_ref(), c.lsb_per_unit)
            }
        };
        model.map(Some).map_err(|source| SetupError {
            origin: config.origin.clone(),
            sensor,
            source,
        })
    };
    let c = &fusion.calibration;
    let mut settings = EngineSettings {
        estimators: fusion
            .estimators
            .iter()
            .map(|e| estimator_spec(e, config.site.gravity_m_s2()))
            .collect(),
        calibration: Calibration {
            accelerometer: model("accelerometer", &c.accel, seed::accel_mpu6050)?,
            gyro: model("gyro", &c.gyro, seed::gyro_mpu6050)?,
            magnetometer: model("magnetometer", &c.mag, seed::mag_hmc5883l)?,
        },
        prefilters: prefilters(&fusion.prefilter),
        ..Default::default()
    };
    for (_, sensor) in config.sensors() {
        let index = sensor.kind.index();
        // With two sensors of a kind, the slower one's limit: stale means all are silent.
        let limit = stale_after_s(sensor.rate_hz);
        let slot = &mut settings.stale_after_s[index];
        *slot = Some(slot.map_or(limit, |l: f64| l.max(limit)));
    }
    Ok(settings)
}

/// The fusion process of `config`: the first one, or the one called `name`.
pub fn fusion_process<'c>(
    config: &'c Config,
    name: Option<&str>,
) -> Option<(&'c str, &'c FusionSettings)> {
    config.processes.iter().find_map(|p| match &p.role {
        shmfusion_config::Role::Fusion(f) if name.is_none_or(|n| n == p.name) => {
            Some((p.name.as_str(), f))
        }
        _ => None,
    })
}

/// The engine's pre-filters of the configured ones.
fn prefilters(configured: &PrefilterConfig) -> PrefilterSettings {
    let filter = |c: Option<ChannelFilter>| match c {
        None => Filter::None,
        Some(ChannelFilter::Median { faults }) => Filter::Median {
            faults: faults as usize,
        },
        Some(ChannelFilter::Diagnostic {
            threshold,
            extrapolation,
            reacquire_after,
        }) => Filter::Diagnostic(DiagnosticSettings {
            threshold,
            extrapolation: match extrapolation {
                Extrapolation::ZeroOrder => FilterExtrapolation::ZeroOrder,
                Extrapolation::FirstOrder => FilterExtrapolation::FirstOrder,
            },
            reacquire_after: Some(reacquire_after),
        }),
        Some(ChannelFilter::ClosestPair) => Filter::ClosestPair,
    };
    PrefilterSettings {
        accelerometer: filter(configured.accelerometer),
        gyro: filter(configured.gyro),
        magnetometer: filter(configured.magnetometer),
        range: filter(configured.range),
        air_temperature: filter(configured.air_temperature),
        air_pressure: filter(configured.air_pressure),
    }
}

/// Overrides a default with a configured value, if there is one.
fn set(slot: &mut f64, configured: Option<f64>) {
    if let Some(value) = configured {
        *slot = value;
    }
}

/// The engine's estimator of `configured`, under local gravity `g` (the configuration's site).
fn estimator_spec(configured: &shmfusion_config::EstimatorSettings, g: f64) -> EstimatorSpec {
    let method = match &configured.method {
        EstimatorMethod::GravityKf(noise) => {
            let mut s = GravityKfSettings::default();
            set(&mut s.gyro_arw_rad_sqrt_s, noise.gyro_noise);
            set(&mut s.accel_noise_m_s2, noise.accel_noise);
            s.gravity_m_s2 = g;
            Method::GravityKf(s)
        }
        EstimatorMethod::Lns(lns) => {
            let noise = &lns.noise;
            match lns.model.unwrap_or_default() {
                LnsModelName::Dissertation => {
                    let mut s = LnsSettings::default();
                    set(&mut s.gyro_noise_rad_sqrt_s, noise.gyro_noise);
                    set(&mut s.accel_noise_m_s2_sqrt_hz, noise.accel_noise);
                    s.gravity_m_s2 = g;
                    Method::Lns(LnsModel::Dissertation(s))
                }
                LnsModelName::Ground => {
                    let mut base = ErrorStateSettings::default();
                    set(&mut base.imu_noise.gyro_noise_density, noise.gyro_noise);
                    set(&mut base.imu_noise.accel_noise_density, noise.accel_noise);
                    base.gravity_m_s2 = g;
                    Method::Lns(LnsModel::Ground(
                        GroundLnsSettings::default().filter_settings(base),
                    ))
                }
            }
        }
        EstimatorMethod::Mekf(noise) => {
            let mut s = MekfSettings::default();
            set(&mut s.gyro_noise, noise.gyro_noise);
            set(&mut s.accel_noise, noise.accel_noise);
            s.gravity_m_s2 = g;
            Method::Mekf(s)
        }
        EstimatorMethod::ErrorState(e) => {
            let mut s = ErrorStateSettings::default();
            set(&mut s.magnetic_declination_rad, e.magnetic_declination_rad);
            set(&mut s.imu_noise.gyro_noise_density, e.noise.gyro_noise);
            set(&mut s.imu_noise.accel_noise_density, e.noise.accel_noise);
            s.gravity_m_s2 = g;
            Method::ErrorState(s)
        }
        EstimatorMethod::Complementary(c) => {
            let tau_s = c.tau_s(g);
            Method::Complementary(ComplementaryConfig {
                tau_s,
                attitude_variance: match (c.accel_vrw, c.gyro_arw) {
                    (Some(v), Some(theta)) => Some(filtered_sigma(tau_s, v, theta, g).powi(2)),
                    _ => None,
                },
                gravity_m_s2: g,
                accel_gate_rad: c.accel_gate_deg.map(f64::to_radians),
                learn_gyro_bias: c.learn_gyro_bias.unwrap_or(true),
            })
        }
    };
    EstimatorSpec {
        name: configured.name.clone(),
        rate_hz: configured.rate_hz,
        method,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_estimators::engine::Sensor;

    #[test]
    fn the_default_configuration_gives_every_estimator_and_sensor_limit() {
        let config = Config::load(None).unwrap();
        let (name, fusion) = fusion_process(&config, None).unwrap();
        assert_eq!(name, "fusion");
        let settings = engine_settings(&config, fusion).unwrap();
        assert_eq!(settings.estimators.len(), fusion.estimators.len());
        assert_eq!(settings.stale_after_s[Sensor::Imu.index()], Some(0.05));
        // Three periods of the 5 Hz GNSS.
        let gnss = settings.stale_after_s[Sensor::Gnss.index()].unwrap();
        assert!((gnss - 0.6).abs() < 1e-12, "{gnss}");
        assert!(shmfusion_estimators::engine::Engine::new(&settings).is_ok());
    }

    #[test]
    fn configured_prefilters_reach_the_engine() {
        let text = shmfusion_config::DEFAULT_TOML.replace(
            "# ---- clients",
            "[process.prefilter]\naccelerometer = { kind = \"median\", faults = 2 }\n\
             range = { kind = \"diagnostic\", threshold = 0.3, extrapolation = \"first_order\" }\n\
             # ---- clients",
        );
        let config = Config::parse(&text, "t.toml").unwrap();
        let (_, fusion) = fusion_process(&config, None).unwrap();
        let settings = engine_settings(&config, fusion).unwrap();
        assert_eq!(
            settings.prefilters.accelerometer,
            Filter::Median { faults: 2 }
        );
        assert_eq!(
            settings.prefilters.range,
            Filter::Diagnostic(DiagnosticSettings {
                threshold: 0.3,
                extrapolation: FilterExtrapolation::FirstOrder,
                reacquire_after: Some(50),
            })
        );
        assert_eq!(settings.prefilters.gyro, Filter::None);
        assert_eq!(Config::parse(&config.to_toml(), "t.toml").unwrap(), config);
    }
}

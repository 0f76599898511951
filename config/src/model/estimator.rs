//! The estimators a fusion process runs, each with its method's settings.

use serde::Serialize;

/// Time constant of the complementary filter when neither `tau_s` nor the noise figures are given
/// (the filter's own default).
pub use shmfusion_estimators::complementary::DEFAULT_TAU_S;

/// One `[[process.estimator]]` table: an estimator the fusion daemon runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorSettings {
    /// Unique within the configuration: it names the estimator's fused-state service and is
    /// what a controller's `estimator` refers to.
    pub name: String,
    /// Output rate, hertz; at most the fusion process's rate (its default).
    pub rate_hz: f64,
    pub method: EstimatorMethod,
}

/// An estimator's method (`kind`) with the method's own settings.
#[derive(Debug, Clone, PartialEq)]
pub enum EstimatorMethod {
    /// The complementary filter, dissertation §5.3.
    Complementary(ComplementarySettings),
    /// The gravity-vector Kalman attitude filter, §5.4.4.
    GravityKf(NoiseSettings),
    /// The local navigation system, §6.5: a ground robot's strapdown navigation
    /// (`model = "ground"`, the default) or the dissertation's 21-state EKF (`"dissertation"`).
    Lns(LnsSettings),
    /// The quaternion error-state EKF (beyond the dissertation).
    ErrorState(ErrorStateSettings),
    /// The attitude MEKF: quaternion, gyro and accelerometer biases, gated gravity and
    /// magnetometer-heading updates (beyond the dissertation).
    Mekf(NoiseSettings),
}

impl EstimatorMethod {
    /// The `kind` as written in the file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            EstimatorMethod::Complementary(_) => "complementary",
            EstimatorMethod::GravityKf(_) => "gravity_kf",
            EstimatorMethod::Lns(_) => "lns",
            EstimatorMethod::ErrorState(_) => "error_state",
            EstimatorMethod::Mekf(_) => "mekf",
        }
    }
}

/// The sensor noise a Kalman estimator is tuned with; an absent figure keeps the estimator's
/// default (an MPU-6050's).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct NoiseSettings {
    /// Gyro angle random walk (white rate noise density), rad/sqrt(s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_noise: Option<f64>,
    /// Accelerometer noise, m/s² (gravity_kf: per-sample sigma including motion acceleration;
    /// lns, mekf: white-noise density, m/s²/sqrt(Hz)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_noise: Option<f64>,
}

/// Which formulation an `lns` estimator runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LnsModel {
    /// Strapdown navigation with what a ground robot knows: zero-velocity and zero-rate updates
    /// at rest, gravity-aided tilt at rest, no lateral or vertical body velocity.
    #[default]
    Ground,
    /// The dissertation's 21-state EKF as printed (§6.5), for reproducing its figures.
    Dissertation,
}

impl LnsModel {
    pub const NAMES: [&'static str; 2] = ["ground", "dissertation"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ground" => Some(LnsModel::Ground),
            "dissertation" => Some(LnsModel::Dissertation),
            _ => None,
        }
    }
}

/// Settings of an `lns` estimator; absent ones keep the estimator's defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LnsSettings {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<LnsModel>,
    #[serde(flatten)]
    pub noise: NoiseSettings,
}

/// Settings of the error-state EKF; absent ones keep the estimator's defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ErrorStateSettings {
    /// Magnetic declination, east of true north positive, rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub magnetic_declination_rad: Option<f64>,
    #[serde(flatten)]
    pub noise: NoiseSettings,
}

/// The complementary filter's time constant, given directly or through the sensor noise figures
/// (dissertation eq. 5.18).
///
/// Both forms are kept as written so that [`crate::Config::to_toml`] reproduces the file's
/// intent: the noise figures document where the time constant comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplementarySettings {
    /// Time constant, seconds. Wins over the noise figures when both are given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_s: Option<f64>,
    /// Accelerometer velocity random walk, m/s^(3/2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_vrw: Option<f64>,
    /// Gyro angle random walk, rad/sqrt(s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_arw: Option<f64>,
    /// Acceleration gate, degrees: a gravity direction this far from the gyro-propagated one
    /// is the body accelerating, and neither tilt nor heading is blended in (absent: the
    /// filter's default, 2°; imufusion's default rejection is 90°).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_gate_deg: Option<f64>,
    /// Whether the integral branch learns the gyro bias (absent: yes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learn_gyro_bias: Option<bool>,
}

impl ComplementarySettings {
    /// The time constant in seconds for gravity `g` (m/s²).
    ///
    /// `tau_s` when given, else `accel_vrw / (g * gyro_arw)`, the variance-optimal crossover of
    /// eq. 5.17. Validation guarantees one of the two forms; a hand-built value with neither
    /// falls back to [`DEFAULT_TAU_S`] rather than produce NaN.
    pub fn tau_s(&self, g: f64) -> f64 {
        match (self.tau_s, self.accel_vrw, self.gyro_arw) {
            (Some(tau_s), _, _) => tau_s,
            (None, Some(accel_vrw), Some(gyro_arw)) => accel_vrw / (g * gyro_arw),
            _ => DEFAULT_TAU_S,
        }
    }
}

impl Default for ComplementarySettings {
    /// The plain default time constant.
    fn default() -> Self {
        ComplementarySettings {
            tau_s: Some(DEFAULT_TAU_S),
            accel_vrw: None,
            gyro_arw: None,
            accel_gate_deg: None,
            learn_gyro_bias: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tau_prefers_the_explicit_time_constant() {
        let both = ComplementarySettings {
            tau_s: Some(0.25),
            accel_vrw: Some(1.0),
            gyro_arw: Some(1.0),
            ..Default::default()
        };
        assert_eq!(both.tau_s(9.80665), 0.25);
        let noise = ComplementarySettings {
            tau_s: None,
            accel_vrw: Some(2.0),
            gyro_arw: Some(0.5),
            ..Default::default()
        };
        assert_eq!(noise.tau_s(2.0), 2.0);
        let neither = ComplementarySettings {
            tau_s: None,
            ..Default::default()
        };
        assert_eq!(neither.tau_s(9.80665), DEFAULT_TAU_S);
    }
}

//! The interface every estimator offers the engine, and the description it is built from.

use super::estimate::Estimate;
use super::sample::Sample;

/// What an estimator did with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// It went into the estimate.
    Used,
    /// This estimator has no use for this sensor.
    Ignored,
    /// It could not be used (e.g. no gravity direction, or time going backwards).
    Refused,
}

impl Handled {
    /// A sample whose update `updated` or not: a gated update (the filter judged the reading
    /// implausible) still moved an initialised filter on in time, so the sample counts as used.
    pub fn after_update(updated: bool, initialised: bool) -> Self {
        if updated || initialised {
            Handled::Used
        } else {
            Handled::Refused
        }
    }
}

/// One estimation method, driven by the engine.
///
/// The engine hands it every accepted sample in time order, then asks for the estimate at each
/// of the estimator's ticks. Samples reach it checked (finite, in range), calibrated and
/// pre-filtered; a stale sensor simply sends nothing, so an estimator must age its own inputs
/// (never assume a sensor it has not heard from reads zero).
pub trait Estimator: Send {
    /// Takes one sample.
    fn handle(&mut self, sample: &Sample) -> Handled;

    /// The estimate at `t_s` (a tick time, not earlier than the last sample handled), or `None`
    /// before the estimator has what it needs to start.
    fn estimate(&mut self, t_s: f64) -> Option<Estimate>;

    /// The longest gap between IMU samples it can integrate across, s. Across a longer one the
    /// engine starts it afresh, and says so in its next output ([`super::Status::restarted`]):
    /// its state no longer follows the body, which is no divergence.
    fn max_imu_gap_s(&self) -> f64 {
        f64::INFINITY
    }
}

/// Settings of the complementary filter (dissertation §5.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplementaryConfig {
    /// Time constant τ, s.
    pub tau_s: f64,
    /// Attitude variance the noise figures predict (eq. 5.17), rad²; `None` when unknown.
    pub attitude_variance: Option<f64>,
    /// Local gravity, m/s² (removed from the reported acceleration).
    pub gravity_m_s2: f64,
    /// The acceleration gate, rad (`None`: the filter's default).
    pub accel_gate_rad: Option<f64>,
    /// Whether the filter learns the gyro bias.
    pub learn_gyro_bias: bool,
}

/// Which method an estimator runs, with its settings.
#[derive(Debug, Clone)]
pub enum Method {
    Complementary(ComplementaryConfig),
    GravityKf(crate::gravity_kf::GravityKfSettings),
    Lns(crate::lns::LnsModel),
    ErrorState(crate::error_state::ErrorStateSettings),
    Mekf(crate::mekf::MekfSettings),
    /// An estimator made by a function, for the engine's own tests.
    #[cfg(test)]
    Test(fn() -> Box<dyn Estimator>),
}

/// One estimator the engine runs: its name (unique, it names its output service), its output
/// rate and its method.
#[derive(Debug, Clone)]
pub struct EstimatorSpec {
    pub name: String,
    pub rate_hz: f64,
    pub method: Method,
}

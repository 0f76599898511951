//! The validated configuration, as the rest of the pipeline sees it.
//!
//! These types hold only values that passed validation when they come from [`Config::parse`]:
//! rates are positive and finite, names are unique, references resolve. They carry no line
//! numbers; those matter only while the file is being read.

use std::path::PathBuf;

use serde::Serialize;
use shm_types::Channel;
use shmfusion_sim::{Preset, Scenario, Trajectory};

pub mod channels;

/// Time constant of the complementary filter when neither `tau_s` nor the noise figures are given
/// (the filter's own default).
pub use shmfusion_estimators::complementary::DEFAULT_TAU_S;

/// How many nominal periods a publisher may stay silent before the health monitor calls it stale
/// (the one staleness rule of every process).
pub const DEFAULT_STALE_AFTER_PERIODS: f64 = shm_types::rules::STALE_AFTER_PERIODS;

/// MCAP chunk size when the logger's `chunk_size_bytes` is absent.
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 262_144;

/// Smallest accepted MCAP chunk: below this the per-chunk overhead dominates the data.
pub const MIN_CHUNK_SIZE_BYTES: u64 = 1024;

/// The whole pipeline: one entry per process that `shmfusion up` starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Prefix of every iceoryx2 service name, so that pipelines with different prefixes never
    /// see each other.
    pub prefix: String,
    /// Where the logger writes its MCAP files.
    pub log_dir: PathBuf,
    /// In file order; names are unique.
    pub processes: Vec<Process>,
    /// The top-level `polling_program`, when the sensors follow one.
    pub polling: Option<PollingSettings>,
    /// Where the robot is: the local gravity of the simulator and every estimator.
    pub site: crate::decode::site::Site,
    /// The file this came from, or `<embedded default>`; repeated in every error.
    pub origin: String,
}

/// One process of the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Process {
    /// Unique within the configuration, so other processes can refer to it (a controller's
    /// `estimator`).
    pub name: String,
    /// What it does; the file's `kind` plus that kind's settings.
    pub role: Role,
}

/// What a process does, with the settings only that kind of process has.
// One value per process, never in bulk: boxing the large fusion variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// A driver publishing one sensor's samples (`kind` = imu, magnetometer, ...).
    Sensor(SensorSettings),
    /// The fusion daemon, estimating state from the sensor samples.
    Fusion(FusionSettings),
    /// A client acting on a fusion process's estimate.
    Controller(ControllerSettings),
    /// The health monitor, watching every publisher's rate.
    Health(HealthSettings),
    /// The MCAP logger, recording every sample.
    Logger(LoggerSettings),
    /// The network bridge: exports channels over Zenoh and imports another pipeline's.
    Bridge(crate::decode::bridge::BridgeSettings),
    /// The live view: every channel served over the Foxglove WebSocket protocol.
    Foxglove(FoxgloveSettings),
}

impl Role {
    /// The `kind` as written in the file: `"imu"`, `"fusion"`, `"logger"`, ...
    pub fn kind_name(&self) -> &'static str {
        match self {
            Role::Sensor(sensor) => sensor.kind.name(),
            Role::Fusion(_) => "fusion",
            Role::Controller(_) => "controller",
            Role::Health(_) => "health",
            Role::Logger(_) => "logger",
            Role::Bridge(_) => "bridge",
            Role::Foxglove(_) => "foxglove",
        }
    }

    /// The nominal loop or publish rate; `None` for the logger, the bridge and the live view,
    /// which only react to samples.
    pub fn rate_hz(&self) -> Option<f64> {
        match self {
            Role::Sensor(sensor) => Some(sensor.rate_hz),
            Role::Fusion(fusion) => Some(fusion.rate_hz),
            Role::Controller(controller) => Some(controller.rate_hz),
            Role::Health(health) => Some(health.rate_hz),
            Role::Logger(_) | Role::Bridge(_) | Role::Foxglove(_) => None,
        }
    }
}

/// The sensors a driver process can publish: the registry's kinds (`shm_types`).
pub use shm_types::SensorKind;

/// Settings of a sensor driver process.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSettings {
    pub kind: SensorKind,
    /// Publish rate, hertz: as written, or, for a sensor the polling program polls, the
    /// program's mean rate (polls per cycle / cycle length), which every process (health
    /// monitor, fusion daemon, simulator) then expects of it.
    pub rate_hz: f64,
    pub source: Source,
    /// The settings of a non-simulated source (`[process.replay]`, `[process.serial]`,
    /// `[process.i2c]`); `None` for `sim`.
    pub device: Option<crate::decode::device_source::DeviceSource>,
    /// What the simulator makes this sensor read; used when `source` is `sim`.
    pub sim: SimSettings,
    /// Its polls in the polling program; `None` for a sensor on its own fixed rate.
    pub polled: Option<Polled>,
    /// An odometry sensor's wheel radius, track and encoder counts per revolution (the keys
    /// `wheel_radius_m`, `track_m`, `ticks_per_rev`); `None` for every other kind.
    pub wheels: Option<shmfusion_formats::Wheels>,
}

impl SensorSettings {
    /// The simulated device of a `sim` source: the preset's, with an odometry sensor's wheel
    /// geometry as configured (its errors stay the preset's).
    pub fn sim_device(&self) -> shmfusion_sim::SensorSettings {
        match (self.sim.preset.settings(), self.wheels) {
            (shmfusion_sim::SensorSettings::Odometry(mut odometry), Some(wheels)) => {
                odometry.wheels = wheels;
                shmfusion_sim::SensorSettings::Odometry(odometry)
            }
            (settings, _) => settings,
        }
    }
}

/// Where the polling program samples one sensor: at `offsets_ns` into every cycle of
/// `cycle_ns`, cycles counted from the pipeline's epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct Polled {
    /// `rate_hz` as written in the file; the program polls the sensor at least this often
    /// (its longest interval is at most 1/rate), which the configuration checked.
    pub written_rate_hz: f64,
    /// The program's cycle, whole nanoseconds ([`PollingSettings::cycle_ns`]).
    pub cycle_ns: u64,
    /// The sensor's slot times from the start of the cycle, ascending.
    pub offsets_ns: Vec<u64>,
}

/// The top-level `polling_program`: a `shmfusion plan-rates --json` file whose slot table the
/// sensors it names follow (README, "plan-rates").
#[derive(Debug, Clone, PartialEq)]
pub struct PollingSettings {
    /// The file, absolute; a relative path in the file is taken from the configuration file's
    /// directory.
    pub path: PathBuf,
    pub program: shmfusion_analysis::rates::PollingProgram,
}

impl PollingSettings {
    /// The cycle in whole nanoseconds. Every process rounds it the same way, so drivers and
    /// the fusion daemon stay in step however long they run (the rounding changes the rate by
    /// less than 1e-7).
    pub fn cycle_ns(&self) -> u64 {
        (self.program.cycle_s() * 1e9).round().max(1.0) as u64
    }

    /// Time from one slot to the next, ns (rounded down).
    pub fn slot_ns(&self) -> u64 {
        self.cycle_ns() / self.program.slots.len() as u64
    }

    /// The slot times of `sensor` from the start of the cycle, ns: slot j at j·cycle/L (so
    /// that the last slot plus one is exactly the cycle). Empty for a sensor not polled.
    pub fn offsets_ns(&self, sensor: &str) -> Vec<u64> {
        let (cycle, slots) = (self.cycle_ns() as u128, self.program.slots.len() as u128);
        self.program
            .slots_of(sensor)
            .into_iter()
            .map(|j| ((j as u128 * cycle + slots / 2) / slots) as u64)
            .collect()
    }

    /// A loop of at least `rate_hz` that repeats with the cycle: n evenly spaced ticks per
    /// cycle (n = ⌈rate·cycle⌉), or, for a loop slower than the cycle, one tick every k cycles
    /// (k = ⌊1/(rate·cycle)⌋). Returned as a phased schedule's (cycle, offsets), ns, from the
    /// cycle start; the mean rate is never below `rate_hz`, so estimators that fit the loop
    /// rate as written fit this one.
    pub fn loop_ticks(&self, rate_hz: f64) -> (u64, Vec<u64>) {
        let cycle = self.cycle_ns();
        let per_cycle = rate_hz * cycle as f64 * 1e-9;
        // The tolerance keeps a rate that already fits the cycle (rate·cycle = n) at n.
        if per_cycle > 1.0 - 1e-9 {
            let n = (per_cycle * (1.0 - 1e-9)).ceil().max(1.0) as u64;
            let offsets = (0..n)
                .map(|j| ((j as u128 * cycle as u128) / n as u128) as u64)
                .collect();
            (cycle, offsets)
        } else {
            let k = ((1.0 / per_cycle) * (1.0 + 1e-9)).floor().max(1.0) as u64;
            (k * cycle, vec![0])
        }
    }
}
/// The trajectory every simulated sensor follows when its `sim` table names none.
pub const DEFAULT_SIM_SCENARIO: Scenario = Scenario::Tilt;

/// The seed of a simulated sensor without one.
pub const DEFAULT_SIM_SEED: u64 = 1;

/// A simulated sensor's settings (`[process.sim]`).
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    pub scenario: SimScenario,
    /// The simulated device; its channel is the sensor kind's.
    pub preset: Preset,
    /// Seeds the sensor's random stream (with the process name, so two processes differ).
    pub seed: u64,
    /// Apply the device's deterministic calibration errors (scale, cross-axis, bias,
    /// g-sensitivity, hard and soft iron), which the fusion daemon's calibration undoes.
    pub device_errors: bool,
    /// Local gravity, m/s²: the configuration's `[site]` (not a key of the sim table).
    pub gravity_m_s2: f64,
}

impl SimSettings {
    /// The trajectory this sensor follows: the scenario (drawn from the seed when random)
    /// under the site's gravity.
    pub fn trajectory(&self) -> Trajectory {
        self.scenario
            .trajectory(self.seed)
            .with_gravity(self.gravity_m_s2)
    }
}

/// The trajectory of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum SimScenario {
    Builtin(Scenario),
    /// A script file, read and checked with the configuration; `path` as resolved.
    Script {
        path: PathBuf,
        trajectory: Trajectory,
    },
}

impl SimScenario {
    /// The trajectory; `seed` draws a random built-in scenario's motion (the sensor's seed).
    pub fn trajectory(&self, seed: u64) -> Trajectory {
        match self {
            SimScenario::Builtin(scenario) => scenario.trajectory(seed),
            SimScenario::Script { trajectory, .. } => trajectory.clone(),
        }
    }

    /// The `scenario` value in the file.
    pub fn name(&self) -> String {
        match self {
            SimScenario::Builtin(scenario) => scenario.name().to_string(),
            SimScenario::Script { path, .. } => path.display().to_string(),
        }
    }
}

/// The channel a sensor kind publishes on.
pub fn sensor_channel(kind: SensorKind) -> Channel {
    kind.channel()
}

/// Where a driver gets its samples. Every source but `sim` has a settings table of the same name
/// (see [`crate::device_source`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// Synthetic samples, so the pipeline runs on any machine without hardware.
    Sim,
    /// A recording: x-io CSV, device lines or a shmfusion MCAP log.
    Replay,
    /// A device on a tty: device lines or NMEA.
    Serial,
    /// A chip on a Linux i2c-dev bus.
    I2c,
}

impl Source {
    /// The `source` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Source::Sim => "sim",
            Source::Replay => "replay",
            Source::Serial => "serial",
            Source::I2c => "i2c",
        }
    }

    /// Every source, for error messages that list the accepted values.
    pub fn all() -> [Source; 4] {
        [Source::Sim, Source::Replay, Source::Serial, Source::I2c]
    }

    /// The inverse of [`Source::name`].
    pub fn from_name(name: &str) -> Option<Source> {
        Source::all()
            .into_iter()
            .find(|source| source.name() == name)
    }
}

/// Settings of the fusion daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionSettings {
    /// Rate of the daemon's loop of absolute deadlines, hertz: no estimator runs faster.
    pub rate_hz: f64,
    /// Corrections applied to the inputs of every estimator; empty for data that is already
    /// calibrated.
    pub calibration: crate::CalibrationSettings,
    /// The pre-filters in front of every estimator's inputs; empty passes values through.
    pub prefilter: crate::PrefilterConfig,
    /// The estimators it runs side by side, in file order; at least one.
    pub estimators: Vec<EstimatorSettings>,
}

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

/// Settings of the controller client.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSettings {
    /// Control loop rate, hertz: the rate of its commands with [`Trigger::Rate`], and of its
    /// stop commands while no fresh state comes with [`Trigger::State`].
    pub rate_hz: f64,
    /// Name of the estimator (a `[[process.estimator]]` of a fusion process) whose state the
    /// controller acts on.
    pub estimator: String,
    /// What makes it compute a command.
    pub trigger: Trigger,
}

/// What makes the controller compute a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Trigger {
    /// Every new state of its estimator, at once (woken by it, as the fusion daemon is woken by
    /// its sensors); a watchdog at `rate_hz` commands a stop while no fresh state comes.
    #[default]
    State,
    /// Its own fixed rate, acting on the newest state (a polling control loop).
    Rate,
}

impl Trigger {
    /// The `trigger` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Trigger::State => "state",
            Trigger::Rate => "rate",
        }
    }

    /// The inverse of [`Trigger::name`].
    pub fn from_name(name: &str) -> Option<Trigger> {
        [Trigger::State, Trigger::Rate]
            .into_iter()
            .find(|t| t.name() == name)
    }
}

/// Settings of the health monitor.
#[derive(Debug, Clone, PartialEq)]
pub struct HealthSettings {
    /// Report and table print rate, hertz.
    pub rate_hz: f64,
    /// A publisher silent for this many of its nominal periods is reported stale.
    pub stale_after_periods: f64,
}

/// Settings of the MCAP logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggerSettings {
    pub compression: Compression,
    /// MCAP chunk size, bytes; at least [`MIN_CHUNK_SIZE_BYTES`].
    pub chunk_size_bytes: u64,
}

impl Default for LoggerSettings {
    fn default() -> Self {
        LoggerSettings {
            compression: Compression::Zstd,
            chunk_size_bytes: DEFAULT_CHUNK_SIZE_BYTES,
        }
    }
}

/// The address the live view listens on when its `address` is absent: this machine only.
pub const DEFAULT_FOXGLOVE_ADDRESS: &str = "127.0.0.1:8765";

/// Settings of the live view (`kind = "foxglove"`).
#[derive(Debug, Clone, PartialEq)]
pub struct FoxgloveSettings {
    /// Where its WebSocket server listens. `127.0.0.1` takes connections from this machine
    /// only; `0.0.0.0` from any (every channel is readable by whoever connects).
    pub address: std::net::SocketAddr,
}

impl Default for FoxgloveSettings {
    fn default() -> Self {
        FoxgloveSettings {
            address: DEFAULT_FOXGLOVE_ADDRESS
                .parse()
                .expect("the default address is an address"),
        }
    }
}

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    Zstd,
    Lz4,
    None,
}

impl Compression {
    /// The `compression` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }

    /// Every compression, for error messages that list the accepted values.
    pub fn all() -> [Compression; 3] {
        [Compression::Zstd, Compression::Lz4, Compression::None]
    }

    /// The inverse of [`Compression::name`].
    pub fn from_name(name: &str) -> Option<Compression> {
        Compression::all().into_iter().find(|c| c.name() == name)
    }
}

impl Config {
    /// The process called `name`.
    pub fn process(&self, name: &str) -> Option<&Process> {
        self.processes.iter().find(|process| process.name == name)
    }

    /// Every estimator of every fusion process, with its process, in file order.
    pub fn estimators(
        &self,
    ) -> impl Iterator<Item = (&Process, &FusionSettings, &EstimatorSettings)> {
        self.processes
            .iter()
            .filter_map(|process| match &process.role {
                Role::Fusion(fusion) => Some((process, fusion)),
                _ => None,
            })
            .flat_map(|(process, fusion)| {
                fusion
                    .estimators
                    .iter()
                    .map(move |estimator| (process, fusion, estimator))
            })
    }

    /// The estimator called `name`, with its fusion process.
    pub fn estimator(&self, name: &str) -> Option<(&Process, &EstimatorSettings)> {
        self.estimators()
            .find(|(_, _, e)| e.name == name)
            .map(|(p, _, e)| (p, e))
    }

    /// Every sensor driver process with its settings, in file order.
    pub fn sensors(&self) -> impl Iterator<Item = (&Process, &SensorSettings)> {
        self.processes
            .iter()
            .filter_map(|process| match &process.role {
                Role::Sensor(sensor) => Some((process, sensor)),
                _ => None,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for kind in SensorKind::ALL {
            assert_eq!(SensorKind::from_name(kind.name()), Some(kind));
        }
        for compression in Compression::all() {
            assert_eq!(
                Compression::from_name(compression.name()),
                Some(compression)
            );
        }
        for source in Source::all() {
            assert_eq!(Source::from_name(source.name()), Some(source));
        }
        assert_eq!(SensorKind::from_name("fusion"), None);
    }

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

    #[test]
    fn logger_has_no_rate() {
        let role = Role::Logger(LoggerSettings::default());
        assert_eq!(role.rate_hz(), None);
        assert_eq!(role.kind_name(), "logger");
    }
}

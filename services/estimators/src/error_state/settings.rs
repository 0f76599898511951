//! Settings of the error-state filter, with defaults for an MPU-6050-grade IMU.
//!
//! Noise densities are continuous-time (per √Hz); the filter scales them by the step. Where a
//! figure comes from the dissertation's measurements the source is named (`errors-allan.md`).

use crate::plausibility::ImuLimits;

/// Gyro angle random walk, rad/s/√Hz: the MPU-6050's Allan figure N ≈ 0.0095 °/s/√Hz (§6.3.5,
/// about twice the datasheet's 0.005), rounded up to 0.01 °/s/√Hz.
const GYRO_ARW: f64 = 0.01 * std::f64::consts::PI / 180.0;
/// Gyro bias instability B ≈ 0.0024 °/s (§6.3.5), as a first-order Markov process with a
/// correlation time of 100 s. Over times short against τ_C it is a random walk with density
/// `B·√(2/τ_C)`, which is how the filter carries it.
const GYRO_BIAS_WALK: f64 = 0.0024 * std::f64::consts::PI / 180.0 * 0.141_421_356_237_309_5;
/// Accelerometer velocity random walk, m/s²/√Hz: the MPU-6050 datasheet's 400 µg/√Hz.
const ACCEL_VRW: f64 = 400e-6 * 9.80665;
/// Accelerometer bias instability ≈ 0.1 mg with τ_C = 100 s, carried like the gyro's.
const ACCEL_BIAS_WALK: f64 = 1e-3 * 0.141_421_356_237_309_5;

const MOTION_NOISE: f64 = 0.5;
const MOTION_DEVIATION: f64 = 1.0;

/// Continuous-time noise densities of the IMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuNoise {
    /// Gyro white noise (angle random walk), rad/s/√Hz.
    pub gyro_noise_density: f64,
    /// Gyro bias random walk, rad/s²/√Hz.
    pub gyro_bias_walk: f64,
    /// Accelerometer white noise (velocity random walk), m/s²/√Hz.
    pub accel_noise_density: f64,
    /// Accelerometer bias random walk, m/s³/√Hz.
    pub accel_bias_walk: f64,
}

impl Default for ImuNoise {
    fn default() -> Self {
        Self {
            gyro_noise_density: GYRO_ARW,
            gyro_bias_walk: GYRO_BIAS_WALK,
            accel_noise_density: ACCEL_VRW,
            accel_bias_walk: ACCEL_BIAS_WALK,
        }
    }
}

/// One-sigma uncertainty of the state when the filter starts or is reset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialSigma {
    /// Roll and pitch error, rad (levelled from the accelerometer: its bias limits it).
    pub tilt_rad: f64,
    /// Heading error, rad.
    pub yaw_rad: f64,
    pub velocity_m_s: f64,
    pub position_m: f64,
    /// Residual gyro bias after the driver's start-up calibration, rad/s.
    pub gyro_bias_rad_s: f64,
    /// Residual accelerometer bias after the §6.3 calibration, m/s²: by default the seed
    /// calibration's ([`ACCEL_RESIDUAL_BIAS_M_S2`](crate::calibration::seed::ACCEL_RESIDUAL_BIAS_M_S2)).
    ///
    /// At rest a horizontal bias and a tilt are one measurement (the gravity update sees
    /// `g·δθ + δb_a`); only a turn, or the climb that a tilt error adds to a forward acceleration
    /// (`a·δθ`, seen by GNSS height and vertical velocity), tells them apart. On a straight drive
    /// that is weak, and the filter moves its tilt by about as much as it thinks the bias may be:
    /// with 0.05 m/s² (ten times the calibration's residual) the simulator's straight drive had
    /// 0.09° pitch RMS with GNSS against 0.02° without, whose tilt is off by the true bias only.
    /// With a bias as large as the prior (0.05 m/s² simulated), GNSS halved the pitch error: the
    /// updates were right, the prior was not.
    pub accel_bias_m_s2: f64,
}

impl Default for InitialSigma {
    fn default() -> Self {
        Self {
            tilt_rad: 2f64.to_radians(),
            yaw_rad: 10f64.to_radians(),
            velocity_m_s: 1.0,
            position_m: 10.0,
            gyro_bias_rad_s: 0.5f64.to_radians(),
            accel_bias_m_s2: crate::calibration::seed::ACCEL_RESIDUAL_BIAS_M_S2,
        }
    }
}

/// Measurement noise of the aiding sensors, one sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AidingNoise {
    /// GNSS position error per ENU axis, m: the dissertation's pseudorange budget, Table 2.1
    /// (6.3 m), as the stationary deviation of a first-order Markov error (the filter's
    /// `GNSS_BIAS` states) of correlation time `gnss_position_correlation_s`.
    pub gnss_position_m: f64,
    /// Correlation time of the GNSS position error, s: the budget's largest terms, ionosphere
    /// and troposphere residuals, change over minutes (the simulator's receiver: 100 s).
    pub gnss_position_correlation_s: f64,
    /// The fix-to-fix (white) part of the GNSS position error per axis, m: receiver noise and
    /// multipath, a few decimetres.
    pub gnss_position_white_m: f64,
    /// GNSS velocity per ENU axis, m/s: Table 2.1 (0.09 m/s).
    pub gnss_velocity_m_s: f64,
    /// Heading from the tilt-compensated magnetometer, rad.
    pub magnetic_yaw_rad: f64,
    /// Velocity at rest during a zero-velocity update, m/s (vibration, creep).
    pub zero_velocity_m_s: f64,
    /// Specific force per axis during a gravity update, m/s²: the accelerometer's noise plus the
    /// small accelerations the stationarity detector lets through.
    pub gravity_m_s2: f64,
    /// Body rate at rest during a zero-angular-rate update, rad/s, added (in variance) to the
    /// gyro's own white noise over the step: the rotation the stationarity detector lets through.
    pub zero_rate_rad_s: f64,
}

impl Default for AidingNoise {
    fn default() -> Self {
        Self {
            gnss_position_m: 6.3,
            gnss_velocity_m_s: 0.09,
            magnetic_yaw_rad: 3f64.to_radians(),
            zero_velocity_m_s: 0.01,
            gravity_m_s2: 0.1,
            gnss_position_correlation_s: 100.0,
            gnss_position_white_m: 0.5,
            zero_rate_rad_s: 0.05f64.to_radians(),
        }
    }
}

/// The gravity (tilt) update while the body moves, after Fusion's acceleration rejection: a
/// specific force whose size is within `max_deviation_m_s2` of g is taken as gravity with the
/// wide noise `noise_m_s2`, which stands for the body's own (unknown, zero-mean) acceleration.
/// Off by default ([`ErrorStateSettings::gravity_in_motion`] `None`): a vehicle's sustained
/// accelerations (a turn's centripetal 1 m/s² changes ‖f‖ by only 0.05 m/s²) are not the white
/// noise the update assumes, and on the simulator's figure-of-eight drive it tilted the filter
/// by 1.4° RMS (against 0.1° without). On x-io's handheld recording it gains little (roll/pitch
/// against imufusion 1.02°/0.27° with it, 1.04°/0.35° without): the gyro carries the tilt
/// between rests well enough. For bodies whose accelerations do average out quickly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityInMotion {
    /// Specific-force noise per axis, m/s²: the typical acceleration of the motion.
    pub noise_m_s2: f64,
    /// Largest |‖f − b_a‖ − g| of a sample taken as gravity, m/s².
    pub max_deviation_m_s2: f64,
}

impl Default for GravityInMotion {
    fn default() -> Self {
        Self {
            noise_m_s2: MOTION_NOISE,
            max_deviation_m_s2: MOTION_DEVIATION,
        }
    }
}

/// What a wheeled ground robot knows about its own motion (the non-holonomic constraint): its
/// body moves along its forward axis only, so the lateral and vertical body velocities are zero
/// up to wheel slip and suspension travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundConstraints {
    /// Lateral and vertical body velocity, one sigma per update, m/s.
    pub velocity_sigma_m_s: f64,
}

impl Default for GroundConstraints {
    fn default() -> Self {
        Self {
            velocity_sigma_m_s: 0.1,
        }
    }
}

/// Thresholds of the stationarity detector (see `stationarity.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationaritySettings {
    /// Largest |‖f − b_a‖ − g| of a still sample, m/s². The MPU-6050's noise at 100 Hz is about
    /// 0.04 m/s² per axis; 0.15 leaves room for vibration.
    pub max_specific_force_deviation_m_s2: f64,
    /// Largest ‖ω − b_g‖ of a still sample, rad/s. 1 °/s is about ten times the MPU-6050's
    /// noise at 100 Hz plus a residual bias of 0.5 °/s, and below drive vibration and turns.
    pub max_angular_rate_rad_s: f64,
    /// How long every sample must have been still before the body counts as stationary, s.
    pub min_still_time_s: f64,
}

impl Default for StationaritySettings {
    fn default() -> Self {
        Self {
            max_specific_force_deviation_m_s2: 0.15,
            max_angular_rate_rad_s: 1f64.to_radians(),
            min_still_time_s: 0.25,
        }
    }
}

/// Limits beyond which the filter is taken to have diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceLimits {
    /// Consecutive gated GNSS (or magnetometer) updates after which the filter, not the sensor,
    /// is taken to be wrong and the states they measure are reset to the measurement.
    pub max_consecutive_gated: u32,
    /// Fastest plausible speed, m/s.
    pub max_speed_m_s: f64,
    /// Largest plausible estimated gyro bias per axis, rad/s.
    pub max_gyro_bias_rad_s: f64,
    /// Largest plausible estimated accelerometer bias per axis, m/s².
    pub max_accel_bias_m_s2: f64,
    /// Largest position standard deviation before the covariance counts as blown up, m.
    pub max_position_sigma_m: f64,
    /// Largest plausible roll or pitch, rad (unbounded for a body that may turn over).
    pub max_tilt_rad: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            max_consecutive_gated: 10,
            max_speed_m_s: 100.0,
            // MPU-6050 zero-rate offset is ±20 °/s before calibration; twice that is a fault.
            max_gyro_bias_rad_s: 40f64.to_radians(),
            // MPU-6050 zero-g offset is about ±0.08 g before calibration.
            max_accel_bias_m_s2: 1.5,
            max_position_sigma_m: 1e5,
            max_tilt_rad: f64::INFINITY,
        }
    }
}

/// Everything [`ErrorStateEkf`](super::ErrorStateEkf) needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStateSettings {
    pub imu_noise: ImuNoise,
    pub initial_sigma: InitialSigma,
    pub aiding_noise: AidingNoise,
    pub stationarity: StationaritySettings,
    pub divergence: DivergenceLimits,
    /// Gravity updates while moving; `None` (the default) restricts them to rest.
    pub gravity_in_motion: Option<GravityInMotion>,
    /// The non-holonomic constraint of a ground robot, applied with every IMU sample; `None`
    /// (the default) for a body that may move in any direction.
    pub ground: Option<GroundConstraints>,
    /// Noise of the wheel odometry's forward speed and yaw rate (`odometry.rs`).
    pub odometry: super::OdometryNoise,
    /// While the stationarity detector says the body is at rest, hold the attitude instead of
    /// integrating the gyro: at rest the body does not turn, so what the gyro reads is its bias
    /// and noise (which the zero-rate update learns from), and integrating it would walk the
    /// heading that nothing else observes (0.5° over five minutes standing on the simulator's
    /// MPU-6050, more while the bias is still being learnt). The price: a rotation slower than
    /// the detector's rate limit at otherwise perfect rest is missed (the zero-rate update
    /// already assumes there is none).
    pub hold_attitude_at_rest: bool,
    /// How long a magnetometer heading or a GNSS velocity in motion keeps the heading
    /// observed, s. Past it, the heading is unobservable: zero-velocity, gravity and ground
    /// updates may then not change it (see `Gain::level_only`).
    pub heading_aid_memory_s: f64,
    /// Plausible IMU input; anything beyond is rejected before it reaches the filter.
    pub imu_limits: ImuLimits,
    /// Longest IMU step the filter integrates, s. A longer gap is rejected: the caller should
    /// realign rather than integrate a rate over it.
    pub max_step_s: f64,
    /// Local gravity, m/s².
    pub gravity_m_s2: f64,
    /// Magnetic declination (east of true north positive), rad, added to magnetic headings.
    pub magnetic_declination_rad: f64,
    /// Gate of the normalised innovation squared: the chi-square quantile at this probability
    /// (0.999 → a good measurement is refused once in a thousand).
    pub gate_probability: GateProbability,
}

impl Default for ErrorStateSettings {
    fn default() -> Self {
        Self {
            imu_noise: ImuNoise::default(),
            initial_sigma: InitialSigma::default(),
            aiding_noise: AidingNoise::default(),
            stationarity: StationaritySettings::default(),
            divergence: DivergenceLimits::default(),
            gravity_in_motion: None,
            ground: None,
            odometry: super::OdometryNoise::default(),
            hold_attitude_at_rest: true,
            heading_aid_memory_s: 30.0,
            imu_limits: ImuLimits::default(),
            max_step_s: 0.1,
            gravity_m_s2: crate::STANDARD_GRAVITY,
            magnetic_declination_rad: 0.0,
            gate_probability: GateProbability::P999,
        }
    }
}

/// The probabilities for which the chi-square gate is tabulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateProbability {
    P99,
    P999,
    /// No gating (every finite innovation is accepted).
    Off,
}

impl GateProbability {
    /// The chi-square quantile for `dof` (1–6) degrees of freedom. Tabulated rather than
    /// computed: the filter needs six numbers, not a statistics library.
    pub fn threshold(self, dof: usize) -> f64 {
        const P99: [f64; 6] = [6.635, 9.210, 11.345, 13.277, 15.086, 16.812];
        const P999: [f64; 6] = [10.828, 13.816, 16.266, 18.467, 20.515, 22.458];
        let i = dof.clamp(1, 6) - 1;
        match self {
            GateProbability::P99 => P99[i],
            GateProbability::P999 => P999[i],
            GateProbability::Off => f64::INFINITY,
        }
    }
}

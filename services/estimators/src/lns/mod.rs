//! The local navigation system's 21-state EKF, dissertation §6.5 (L6147–6300; digest
//! fusion-lns.md §1).
//!
//! The state (see [`model`]) holds heading, pitch and roll with their rates and Markov angular
//! accelerations, the gyro errors, the trajectory-frame accelerations n with Markov derivatives,
//! and the accelerometer errors. The transition is linear (Φ·x); the IMU's six readings are the
//! measurement through the non-linear h of (6.17) inverted, with the digest's sign fix in h6.
//!
//! The printed recursion (6.23)–(6.24) is the information form with R where R⁻¹ belongs
//! (\[GARBLED\]); this filter uses the equivalent standard gain `K = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹` and the
//! Joseph covariance update, symmetrised. Speed and distance are integrated from the filtered
//! forward acceleration n_y, `v_i = v_{i−1} + n_y·Δt`, `s_i = s_{i−1} + v_i·Δt` (digest \[INF\]),
//! and the 2-D position by projecting each distance step along the heading (fig. 6.22).
//!
//! Axes: the filter works in the dissertation's (x right, y forward, z up); inputs are FLU and
//! outputs are shmfusion's Z-Y-X angles: roll φ = χ, pitch θ = −β, yaw ψ = α, with the position in
//! ENU (east, north) taking ψ = 0 as east.

pub mod ground;
pub mod model;

use nalgebra::{Matrix6, SVector, Vector2, Vector3};

use crate::attitude::wrap_pi;
use crate::kalman::{self, FilterStatus};
use crate::plausibility::ImuLimits;
use crate::rejected::{self, Rejected};
use model::*;

/// Which LNS an `lns` estimator runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LnsModel {
    /// The ground robot's navigation ([`ground`]): the default.
    Ground(crate::error_state::ErrorStateSettings),
    /// The dissertation's 21-state EKF as printed, for reproducing its figures.
    Dissertation(LnsSettings),
}

impl Default for LnsModel {
    fn default() -> Self {
        LnsModel::Ground(ground::GroundLnsSettings::default().filter_settings(Default::default()))
    }
}

/// Settings of [`LnsFilter`]. The text gives no numbers (L6254: "chosen on the physical
/// model"); the defaults are an MPU-6050 on a small ground robot: gyro 0.009145 °/s/√Hz (the
/// seed's Allan figure), accelerometer 400 µg/√Hz (datasheet), angular accelerations of about
/// 1 rad/s² and jerks of about 1 m/s³ changing over half a second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LnsSettings {
    pub gravity_m_s2: f64,
    /// The gyro rows of h: the seed's simplified rates or the exact Euler rates.
    pub kinematics: Kinematics,
    pub markov: MarkovParameters,
    /// Gyro white-noise density (N_α, N_β, N_χ of L6250, read as the ω channels' noise), rad/√s.
    pub gyro_noise_rad_sqrt_s: f64,
    /// Accelerometer white-noise density (N_nx, N_ny, N_nz), m/s²/√Hz.
    pub accel_noise_m_s2_sqrt_hz: f64,
    /// Random-walk densities of the gyro and accelerometer errors (the text's zero; digest
    /// \[INF\] "add a small Q"), rad/s/√s and m/s²/√s.
    pub gyro_error_walk: f64,
    pub accel_error_walk: f64,
    /// Initial standard deviations: angles (rad), angle rates (rad/s), gyro errors (rad/s),
    /// accelerations n (m/s²), accelerometer errors (m/s²).
    pub initial_angle_sigma: f64,
    pub initial_rate_sigma: f64,
    pub initial_gyro_error_sigma: f64,
    pub initial_accel_sigma: f64,
    pub initial_accel_error_sigma: f64,
    /// Heading at initialisation, rad (α is unobservable: it is integrated from here).
    pub initial_heading_rad: f64,
    /// IMU samples averaged for the initial pitch and roll (the robot is assumed still while
    /// they arrive); 1 starts from the first sample alone.
    pub initial_samples: u32,
    /// Longest step that is propagated, s; a longer gap resets the filter.
    pub max_step_s: f64,
    /// Innovation gate on the six-dimensional NIS.
    pub gate: f64,
    /// Gate refusals in a row that count as divergence.
    pub max_rejections_in_a_row: u32,
    /// Pitch or roll beyond which the model (small pitch and roll, L6188) no longer holds and
    /// the filter counts as diverged, rad.
    pub max_tilt_rad: f64,
    /// Trajectory acceleration |n| beyond which the filter counts as diverged, m/s² (a ground
    /// robot at low speed, L6188; an upside-down accelerometer otherwise reads as −2 g of n_z).
    pub max_acceleration_m_s2: f64,
    /// Integrated speed beyond which the filter counts as diverged, m/s (a robot at low speed;
    /// standing still, the printed model's speed reached −63 m/s in 270 s).
    pub max_speed_m_s: f64,
    pub limits: ImuLimits,
}

impl Default for LnsSettings {
    fn default() -> Self {
        let angle = Markov {
            tau_s: 0.5,
            variance: 1.0,
        };
        let jerk = Markov {
            tau_s: 0.5,
            variance: 1.0,
        };
        Self {
            gravity_m_s2: crate::STANDARD_GRAVITY,
            kinematics: Kinematics::Seed,
            markov: MarkovParameters {
                angles: [angle; 3],
                accelerations: [jerk; 3],
            },
            gyro_noise_rad_sqrt_s: 0.009145f64.to_radians(),
            accel_noise_m_s2_sqrt_hz: 400e-6 * crate::STANDARD_GRAVITY,
            gyro_error_walk: 1e-6,
            accel_error_walk: 1e-5,
            // After averaging `initial_samples` at rest: noise/√100 plus a calibrated bias.
            initial_angle_sigma: 0.003,
            initial_rate_sigma: 0.05,
            // A gyro whose bias was calibrated (the seed leaves 0.0074 °/s, Table 6.8).
            initial_gyro_error_sigma: 2e-4,
            initial_accel_sigma: 0.05,
            initial_accel_error_sigma: 0.02,
            initial_heading_rad: 0.0,
            initial_samples: 100,
            max_step_s: 0.5,
            // Loose: a step in acceleration (a robot starting or braking) is outside the Markov
            // prior and gives a NIS of ~650 per m/s²; faults (tens of m/s²) are still refused.
            gate: 1e4,
            max_rejections_in_a_row: 50,
            max_tilt_rad: 70f64.to_radians(),
            max_acceleration_m_s2: 1.5 * crate::STANDARD_GRAVITY,
            max_speed_m_s: 10.0,
            limits: ImuLimits::default(),
        }
    }
}

/// Speed, distance and position integrated from the filtered forward acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Odometry {
    /// Forward speed, m/s.
    pub speed_m_s: f64,
    /// Distance travelled along the track, m.
    pub distance_m: f64,
    /// Horizontal position (east, north) from the start, m.
    pub position_en_m: Vector2<f64>,
}

#[derive(Debug, Clone)]
pub struct LnsFilter {
    settings: LnsSettings,
    x: State,
    p: Covariance,
    odometry: Odometry,
    /// Time propagated but not yet integrated into the odometry, s.
    pending_dt_s: f64,
    /// Sums of the rates and specific forces (dissertation axes) and their count, while
    /// initialising.
    initial_sum: (Vector3<f64>, Vector3<f64>, u32),
    status: FilterStatus,
}

/// Largest variance of any state before the filter counts as diverged.
const MAX_VARIANCE: f64 = 1e6;

impl LnsFilter {
    pub fn new(settings: LnsSettings) -> Self {
        let mut filter = Self {
            settings,
            x: State::zeros(),
            p: Covariance::zeros(),
            odometry: Odometry::default(),
            pending_dt_s: 0.0,
            initial_sum: (Vector3::zeros(), Vector3::zeros(), 0),
            status: FilterStatus::default(),
        };
        filter.p = filter.initial_covariance();
        filter
    }

    pub fn settings(&self) -> &LnsSettings {
        &self.settings
    }

    /// The 21 states in the dissertation's axes (indices in [`model`]).
    pub fn state(&self) -> &State {
        &self.x
    }

    pub fn covariance(&self) -> &Covariance {
        &self.p
    }

    pub fn status(&self) -> FilterStatus {
        self.status
    }

    pub fn odometry(&self) -> &Odometry {
        &self.odometry
    }

    /// (roll φ, pitch θ, yaw ψ), rad, shmfusion's Z-Y-X convention: φ = χ, θ = −β, ψ = α.
    pub fn euler(&self) -> Option<(f64, f64, f64)> {
        self.status
            .initialised
            .then(|| (self.x[CHI], -self.x[BETA], wrap_pi(self.x[ALPHA])))
    }

    fn initial_covariance(&self) -> Covariance {
        let s = &self.settings;
        let mut d = SVector::<f64, N>::zeros();
        for b in ANGLE_BLOCKS {
            d[b] = s.initial_angle_sigma.powi(2);
            d[b + 1] = s.initial_rate_sigma.powi(2);
        }
        for (i, b) in ANGLE_BLOCKS.iter().enumerate() {
            d[b + 2] = s.markov.angles[i].variance;
        }
        // The heading starts where it is told; it is not measured, so its variance is small.
        d[ALPHA] = 0.0;
        for (i, b) in ACCEL_BLOCKS.iter().enumerate() {
            d[*b] = s.initial_accel_sigma.powi(2);
            d[b + 1] = s.markov.accelerations[i].variance;
        }
        for i in 0..3 {
            d[GYRO_ERROR + i] = s.initial_gyro_error_sigma.powi(2);
            d[ACCEL_ERROR + i] = s.initial_accel_error_sigma.powi(2);
        }
        Covariance::from_diagonal(&d)
    }

    /// Collects IMU samples (dissertation axes) and, once `initial_samples` are in, starts from
    /// their mean: pitch and roll from the specific force, rates from the gyro, n = 0, errors 0,
    /// heading from the settings (or kept after a reset).
    fn initialise(&mut self, w: &Vector3<f64>, a: &Vector3<f64>) -> Result<(), Rejected> {
        if a.norm() < 0.1 * self.settings.gravity_m_s2 {
            return Err(Rejected::Implausible {
                what: "specific force without a direction",
            });
        }
        let (sum_w, sum_a, count) = &mut self.initial_sum;
        *sum_w += w;
        *sum_a += a;
        *count += 1;
        if *count < self.settings.initial_samples.max(1) {
            return Ok(());
        }
        let (w, a) = (*sum_w / *count as f64, *sum_a / *count as f64);
        self.initial_sum = (Vector3::zeros(), Vector3::zeros(), 0);
        let heading = if self.status.resets > 0 {
            self.x[ALPHA]
        } else {
            self.settings.initial_heading_rad
        };
        // At rest a = g·(−cosβ·sinχ, sinβ, cosβ·cosχ) (digest §1.1).
        let beta = a.y.atan2(a.x.hypot(a.z));
        let chi = (-a.x).atan2(a.z);
        let mut x = State::zeros();
        x[ALPHA] = heading;
        x[ALPHA_RATE] = w.z;
        x[BETA] = beta;
        x[BETA_RATE] = w.x * chi.cos() + w.z * chi.sin();
        x[CHI] = chi;
        x[CHI_RATE] = w.y;
        self.x = x;
        self.p = self.initial_covariance();
        self.status.initialised = true;
        self.status.accepted();
        Ok(())
    }

    /// Propagates the state over `dt_s` (eq. 6.21–6.22). Before initialisation it does nothing;
    /// a step longer than `max_step_s` resets the filter.
    pub fn predict(&mut self, dt_s: f64) -> Result<(), Rejected> {
        if !self.status.initialised {
            return Ok(());
        }
        rejected::step_or_reset(dt_s, self.settings.max_step_s, || self.reset())?;
        self.integrate_odometry();
        let s = &self.settings;
        let phi = transition(dt_s, &s.markov);
        self.x = propagate(&self.x, &phi);
        self.x[ALPHA] = wrap_pi(self.x[ALPHA]);
        let mut q = SVector::<f64, N>::zeros();
        for (i, b) in ANGLE_BLOCKS.iter().enumerate() {
            q[b + 2] = s.markov.angles[i].step_variance(dt_s);
        }
        for (i, b) in ACCEL_BLOCKS.iter().enumerate() {
            q[b + 1] = s.markov.accelerations[i].step_variance(dt_s);
        }
        for i in 0..3 {
            q[GYRO_ERROR + i] = s.gyro_error_walk.powi(2) * dt_s;
            q[ACCEL_ERROR + i] = s.accel_error_walk.powi(2) * dt_s;
        }
        kalman::predict_covariance(&mut self.p, &phi, &q);
        self.pending_dt_s = dt_s;
        self.check_divergence();
        Ok(())
    }

    /// Corrects with one IMU sample: specific force `f` (m/s²) and angular rate `w` (rad/s),
    /// both body FLU. The first sample (and the first after a reset) initialises the filter.
    /// Returns the normalised innovation squared.
    pub fn update_imu(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) -> Result<f64, Rejected> {
        let limits = &self.settings.limits;
        rejected::bounded("specific force", f.iter(), limits.max_specific_force_m_s2)?;
        rejected::bounded("angular rate", w.iter(), limits.max_angular_rate_rad_s)?;
        let (a, w) = (to_dissertation_axes(f), to_dissertation_axes(w));
        if !self.status.initialised {
            return self.initialise(&w, &a).map(|()| 0.0);
        }
        let g = self.settings.gravity_m_s2;
        let z = Measurement::new(w.x, w.y, w.z, a.x, a.y, a.z);
        let kinematics = self.settings.kinematics;
        let y = z - measure_with(&self.x, g, kinematics);
        let h = jacobian_with(&self.x, g, kinematics);
        let dt = self.pending_dt_s.max(1e-3);
        let gyro_var = self.settings.gyro_noise_rad_sqrt_s.powi(2) / dt;
        let accel_var = self.settings.accel_noise_m_s2_sqrt_hz.powi(2) / dt;
        let r = Matrix6::from_diagonal(&SVector::<f64, M>::new(
            gyro_var, gyro_var, gyro_var, accel_var, accel_var, accel_var,
        ));
        let result = kalman::update(
            &mut self.x,
            &mut self.p,
            &y,
            &h,
            &r,
            self.settings.gate,
            "IMU",
        );
        match result {
            Ok(_) => self.status.accepted(),
            Err(_) => self.status.rejected(),
        }
        self.x[ALPHA] = wrap_pi(self.x[ALPHA]);
        self.integrate_odometry();
        self.check_divergence();
        result
    }

    /// One IMU step: predict over `dt_s`, then correct with the sample.
    pub fn step(&mut self, dt_s: f64, f: &Vector3<f64>, w: &Vector3<f64>) -> Result<f64, Rejected> {
        self.predict(dt_s)?;
        self.update_imu(f, w)
    }

    /// Adds the pending step to speed, distance and position with the current n_y and α.
    fn integrate_odometry(&mut self) {
        let dt = std::mem::take(&mut self.pending_dt_s);
        if dt == 0.0 {
            return;
        }
        let o = &mut self.odometry;
        o.speed_m_s += self.x[NY] * dt;
        let ds = o.speed_m_s * dt;
        o.distance_m += ds;
        let (s, c) = self.x[ALPHA].sin_cos();
        o.position_en_m += Vector2::new(c, s) * ds;
    }

    fn check_divergence(&mut self) {
        let s = &self.settings;
        let tilted = self.x[BETA].abs() > s.max_tilt_rad || self.x[CHI].abs() > s.max_tilt_rad;
        let n = Vector3::new(self.x[NX], self.x[NY], self.x[NZ]);
        // A NaN acceleration (or limit) counts as too large.
        let norm = n.norm();
        let too_fast =
            norm.is_nan() || s.max_acceleration_m_s2.is_nan() || norm > s.max_acceleration_m_s2;
        let speed = self.odometry.speed_m_s.abs();
        let runaway = speed.is_nan() || speed > s.max_speed_m_s;
        if runaway {
            // What diverged is the speed: it restarts from rest, the track so far is kept.
            self.odometry.speed_m_s = 0.0;
        }
        if self.status.rejections_in_a_row > s.max_rejections_in_a_row
            || tilted
            || too_fast
            || runaway
            || !self.x.iter().all(|v| v.is_finite())
            || !kalman::covariance_healthy(&self.p, MAX_VARIANCE)
        {
            self.reset();
        }
    }

    /// Divergence: the filter restarts from the next IMU sample. The odometry is kept (it is an
    /// integral the reset cannot improve); the heading carries over if it is finite.
    fn reset(&mut self) {
        if !self.x[ALPHA].is_finite() {
            self.x[ALPHA] = self.settings.initial_heading_rad;
        }
        if !self.odometry.speed_m_s.is_finite()
            || !self.odometry.position_en_m.iter().all(|v| v.is_finite())
        {
            self.odometry = Odometry::default();
        }
        self.pending_dt_s = 0.0;
        self.initial_sum = (Vector3::zeros(), Vector3::zeros(), 0);
        self.p = self.initial_covariance();
        self.status.diverged();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = crate::STANDARD_GRAVITY;

    fn one_sample() -> LnsSettings {
        LnsSettings {
            initial_samples: 1,
            ..Default::default()
        }
    }

    #[test]
    fn initialises_from_the_mean_of_the_first_samples() {
        let mut lns = LnsFilter::new(LnsSettings {
            initial_samples: 10,
            ..Default::default()
        });
        for i in 0..10 {
            assert!(lns.euler().is_none());
            // Noise of ±0.1 m/s² on the forward axis averages out.
            let f = Vector3::new(if i % 2 == 0 { 0.1 } else { -0.1 }, 0.0, G);
            lns.update_imu(&f, &Vector3::zeros()).unwrap();
            let _ = lns.predict(0.01);
        }
        assert!(lns.euler().unwrap().1.abs() < 1e-12);
    }

    #[test]
    fn at_rest_it_stays_level_and_still() {
        let mut lns = LnsFilter::new(one_sample());
        let f = Vector3::new(0.0, 0.0, G);
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        for _ in 0..1000 {
            lns.step(0.01, &f, &Vector3::zeros()).unwrap();
        }
        let (roll, pitch, yaw) = lns.euler().unwrap();
        assert!(roll.abs() < 1e-9 && pitch.abs() < 1e-9 && yaw.abs() < 1e-9);
        assert!(lns.odometry().position_en_m.norm() < 1e-9);
    }

    #[test]
    fn frames_map_as_documented() {
        // Nose down by 0.2 rad (θ = +0.2, β = −0.2): the forward axis reads −g·sin θ.
        let pitch = 0.2f64;
        let f = Vector3::new(-G * pitch.sin(), 0.0, G * pitch.cos());
        let mut lns = LnsFilter::new(one_sample());
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        let (roll, p, _) = lns.euler().unwrap();
        assert!((p - pitch).abs() < 1e-12 && roll.abs() < 1e-12);
        assert!((lns.state()[BETA] + pitch).abs() < 1e-12);
        // Right side down (φ = +0.2): the left axis reads +g·sin φ.
        let f = Vector3::new(0.0, G * 0.2f64.sin(), G * 0.2f64.cos());
        let mut lns = LnsFilter::new(one_sample());
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        assert!((lns.euler().unwrap().0 - 0.2).abs() < 1e-12);
        // A left turn (FLU ω_z > 0) increases the heading.
        for _ in 0..100 {
            lns.step(0.01, &f, &Vector3::new(0.0, 0.0, 0.1)).unwrap();
        }
        assert!(lns.euler().unwrap().2 > 0.05);
    }

    #[test]
    fn bad_input_is_refused_without_changing_the_filter() {
        let mut lns = LnsFilter::new(one_sample());
        let f = Vector3::new(0.0, 0.0, G);
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        lns.step(0.01, &f, &Vector3::zeros()).unwrap();
        let (x, p) = (*lns.state(), *lns.covariance());
        assert!(lns
            .update_imu(&Vector3::new(f64::NAN, 0.0, G), &Vector3::zeros())
            .is_err());
        assert!(lns.update_imu(&f, &Vector3::new(0.0, 1e3, 0.0)).is_err());
        assert!(lns.predict(f64::NAN).is_err());
        assert!(lns.predict(-1.0).is_err());
        assert_eq!((*lns.state(), *lns.covariance()), (x, p));
        assert_eq!(lns.status().resets, 0);
    }

    #[test]
    fn a_gap_or_a_wild_sensor_resets_and_flags() {
        let mut lns = LnsFilter::new(one_sample());
        let f = Vector3::new(0.0, 0.0, G);
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        assert!(lns.predict(3.0).is_err());
        assert!(lns.status().reset && !lns.status().initialised);
        lns.update_imu(&f, &Vector3::zeros()).unwrap();
        assert!(!lns.status().reset);
        // An accelerometer stuck upside down is refused until the filter declares divergence.
        let flipped = Vector3::new(0.0, 0.0, -G);
        let mut resets = 0;
        for _ in 0..200 {
            let _ = lns.step(0.01, &flipped, &Vector3::zeros());
            resets = lns.status().resets;
        }
        assert!(resets >= 2, "resets {resets}");
        assert!(lns.state().iter().all(|v| v.is_finite()));
    }
}

//! Multiplicative extended Kalman filter for attitude (an AHRS): the attitude quaternion with the
//! gyro's and the accelerometer's biases, aided by gravity and, when there is one, the
//! magnetometer's heading.
//!
//! Nine error states: the attitude error as a small rotation in the navigation frame (ENU,
//! `q_true = exp(δθ)·q̂`, so its z component is the heading error), the gyro bias (rad/s) and the
//! accelerometer bias (m/s²), both in body axes. Between samples the quaternion turns by the
//! step's mean bias-corrected rate plus its coning term (second-order exact for rates sampled at
//! instants). Each accelerometer sample is a measurement of gravity, `f = Rᵀ·(0, 0, g) + b_a`:
//! as the body turns, a nav-frame tilt error and a body-frame bias move apart, so the filter
//! learns the accelerometer bias that a fixed-gain filter leaves in its tilt, and the gyro bias
//! that would otherwise drift it.
//!
//! Linear acceleration is not gravity: a sample whose innovation is improbable under the
//! predicted covariance (normalised innovation squared beyond [`MekfSettings::gate_nis`]) is
//! left out, and so is the magnetometer while the tilt is gated (its tilt compensation would
//! carry the tilt error times the tangent of the dip). When every sample has been left out for
//! [`MekfSettings::max_gated_s`] the filter takes itself to have drifted and widens its tilt
//! covariance, so the references come back in.
//!
//! Neither update changes what it cannot see: gravity updates leave the heading alone, and the
//! magnetometer's heading update moves the heading and the gyro bias only; both keep the
//! covariance consistent with the gain actually used (Joseph form).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

use crate::attitude::{tilt_from_specific_force, wrap_pi, yaw_from_magnetic_field};
use crate::complementary::Euler;
use crate::STANDARD_GRAVITY;

type Matrix9 = SMatrix<f64, 9, 9>;
type Vector9 = SVector<f64, 9>;

/// Blocks of the error state.
const THETA: usize = 0;
const GYRO_BIAS: usize = 3;
const ACCEL_BIAS: usize = 6;

/// Settings of [`Mekf`]; the defaults are an MPU-6050's figures (as the simulator's preset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MekfSettings {
    /// Gyro white-noise density (angle random walk), rad/√s.
    pub gyro_noise: f64,
    /// Accelerometer white-noise density (velocity random walk), m/s²/√Hz.
    pub accel_noise: f64,
    /// Relative error of the gyro's scale factors and alignment, one sigma: each step adds
    /// its share of the turn, `(σ·|ω|·dt)²`, to the attitude's variance, so fast turning
    /// trusts the gyro less.
    pub gyro_scale_error: f64,
    /// Random walk of the gyro bias, rad/s/√s.
    pub gyro_bias_walk: f64,
    /// Random walk of the accelerometer bias, m/s²/√s.
    pub accel_bias_walk: f64,
    /// Standard deviation of the gyro bias at start, rad/s.
    pub initial_gyro_bias: f64,
    /// Standard deviation of the accelerometer bias at start, m/s².
    pub initial_accel_bias: f64,
    /// Standard deviation of one magnetometer heading, rad.
    pub heading_noise: f64,
    /// Local gravity, m/s².
    pub gravity_m_s2: f64,
    /// Gate of a gravity update: the largest normalised innovation squared (3 degrees of
    /// freedom) taken as gravity.
    pub gate_nis: f64,
    /// Gate of a heading update (1 degree of freedom).
    pub heading_gate_nis: f64,
    /// After this long with every gravity update gated, the tilt covariance is widened, s.
    pub max_gated_s: f64,
    /// Steps longer than this (a gap in the IMU stream) start the filter afresh, s.
    pub max_step_s: f64,
}

impl Default for MekfSettings {
    fn default() -> Self {
        Self {
            // MPU-6050: 0.009145 °/s/√Hz (the seed's Allan run, §6.3.5).
            gyro_noise: 0.009145f64.to_radians(),
            // MPU-6050 datasheet: 400 µg/√Hz.
            accel_noise: 400e-6 * STANDARD_GRAVITY,
            // The bias instabilities (0.0024 °/s, 0.00047 m/s², over about 100 s) as walks that
            // reach them in 100 s; slow against the attitude's time constants.
            // Between the seed's calibrated residual (0.2 %) and a factory-trimmed device's
            // (a few per cent): trusting the gyro fully while it turns at 200 °/s would let a
            // 1 % scale error tilt the estimate faster than gravity can pull it back.
            gyro_scale_error: 0.005,
            gyro_bias_walk: 0.0024f64.to_radians() / 10.0,
            accel_bias_walk: 5e-4 / 10.0,
            // A calibrated device's residuals are 0.01 °/s and 0.005 m/s²; these are wide
            // enough for a merely factory-trimmed one (too narrow a prior gates every
            // gravity update once the body turns and its bias shows).
            initial_gyro_bias: 1f64.to_radians(),
            initial_accel_bias: 0.2,
            // An HMC5883L's noise at 100 Hz (0.7°) with its calibration residuals.
            heading_noise: 2f64.to_radians(),
            gravity_m_s2: STANDARD_GRAVITY,
            // χ²(3) at p = 0.001: pure noise is gated once in a thousand samples.
            gate_nis: 16.27,
            // χ²(1) at p = 0.001.
            heading_gate_nis: 10.83,
            // Longer than a ground robot's turn or a hand's burst of motion.
            max_gated_s: 20.0,
            max_step_s: 0.5,
        }
    }
}

/// What an update did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Update {
    /// The reference entered the estimate.
    Applied,
    /// The reference was judged not to be gravity (or, for the heading, not the Earth's field).
    Gated,
}

/// The filter.
#[derive(Debug, Clone)]
pub struct Mekf {
    settings: MekfSettings,
    attitude: UnitQuaternion<f64>,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    covariance: Matrix9,
    last_time_s: Option<f64>,
    last_rate: Vector3<f64>,
    /// How long every gravity update has been gated, s.
    gated_for_s: f64,
    /// Whether a heading reference has ever been applied (until then yaw is the start's).
    heading_seen: bool,
}

impl Mekf {
    pub fn new(settings: MekfSettings) -> Self {
        Self {
            settings,
            attitude: UnitQuaternion::identity(),
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            covariance: Matrix9::zeros(),
            last_time_s: None,
            last_rate: Vector3::zeros(),
            gated_for_s: 0.0,
            heading_seen: false,
        }
    }

    pub fn settings(&self) -> &MekfSettings {
        &self.settings
    }

    pub fn is_initialised(&self) -> bool {
        self.last_time_s.is_some()
    }

    /// Attitude, body → ENU.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.attitude
    }

    pub fn angles(&self) -> Euler {
        Euler::of(&self.attitude)
    }

    /// Estimated gyro bias, rad/s (subtract it from a reading).
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.gyro_bias
    }

    /// Estimated accelerometer bias, m/s².
    pub fn accel_bias(&self) -> Vector3<f64> {
        self.accel_bias
    }

    /// Variances of roll-, pitch- and yaw-axis errors (navigation frame), rad².
    pub fn attitude_variance(&self) -> Vector3<f64> {
        Vector3::new(
            self.covariance[(0, 0)],
            self.covariance[(1, 1)],
            self.covariance[(2, 2)],
        )
    }

    /// Takes one IMU sample at `time_s` (specific force `f`, m/s², angular rate `w`, rad/s, body
    /// FLU) with the newest magnetometer field `m` (µT) if a fresh one exists. Returns false,
    /// and changes nothing, when the sample is unusable (non-finite, no gravity direction, time
    /// going backwards).
    pub fn update(
        &mut self,
        time_s: f64,
        f: &Vector3<f64>,
        w: &Vector3<f64>,
        m: Option<&Vector3<f64>>,
    ) -> bool {
        if !time_s.is_finite() || !w.iter().all(|v| v.is_finite()) {
            return false;
        }
        let Some((roll, pitch)) = tilt_from_specific_force(f) else {
            return false;
        };
        let step = self.last_time_s.map(|last| time_s - last);
        if matches!(step, Some(dt) if dt <= 0.0) {
            return false;
        }
        match step {
            Some(dt) if dt <= self.settings.max_step_s => {
                self.predict(dt, w);
                if self.gravity_update(dt, f) == Update::Applied {
                    if let Some(m) = m {
                        self.heading_update(m);
                    }
                }
            }
            _ => self.start(roll, pitch, m),
        }
        self.last_rate = *w;
        self.last_time_s = Some(time_s);
        true
    }

    /// Starts from the references: tilt from the accelerometer, heading from the magnetometer
    /// (or the previous heading).
    fn start(&mut self, roll: f64, pitch: f64, m: Option<&Vector3<f64>>) {
        let s = self.settings;
        let heading = m.and_then(|m| yaw_from_magnetic_field(m, roll, pitch));
        let yaw = heading.unwrap_or_else(|| self.angles().yaw);
        self.heading_seen = heading.is_some();
        self.attitude = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let tilt_sigma = (s.initial_accel_bias / s.gravity_m_s2).max(1e-3);
        let mut p = Matrix9::zeros();
        p[(0, 0)] = tilt_sigma.powi(2);
        p[(1, 1)] = tilt_sigma.powi(2);
        p[(2, 2)] = if heading.is_some() {
            (5.0 * s.heading_noise).powi(2)
        } else {
            // Unknown and unobservable without a heading reference; kept finite, it only
            // bounds the heading's correlations.
            1.0
        };
        for i in 0..3 {
            p[(GYRO_BIAS + i, GYRO_BIAS + i)] = s.initial_gyro_bias.powi(2);
            p[(ACCEL_BIAS + i, ACCEL_BIAS + i)] = s.initial_accel_bias.powi(2);
        }
        self.covariance = p;
        self.gyro_bias = Vector3::zeros();
        self.accel_bias = Vector3::zeros();
        self.gated_for_s = 0.0;
    }

    /// Turns the attitude by the step's rotation and propagates the covariance.
    fn predict(&mut self, dt: f64, w: &Vector3<f64>) {
        let (w0, w1) = (self.last_rate - self.gyro_bias, w - self.gyro_bias);
        let rotation = (w0 + w1) * (0.5 * dt) + w0.cross(&w1) * (dt * dt / 12.0);
        let half = self.attitude * UnitQuaternion::from_scaled_axis(rotation * 0.5);
        self.attitude *= UnitQuaternion::from_scaled_axis(rotation);
        // δθ' = δθ − R·δb_g·dt: the bias error turns the attitude in body axes.
        let mut phi = Matrix9::identity();
        let r_mid = half.to_rotation_matrix().into_inner();
        phi.fixed_view_mut::<3, 3>(THETA, GYRO_BIAS)
            .copy_from(&(-r_mid * dt));
        let s = &self.settings;
        let mut q = Matrix9::zeros();
        let turn = (s.gyro_scale_error * rotation.norm()).powi(2);
        for i in 0..3 {
            q[(THETA + i, THETA + i)] = s.gyro_noise.powi(2) * dt + turn;
            q[(GYRO_BIAS + i, GYRO_BIAS + i)] = s.gyro_bias_walk.powi(2) * dt;
            q[(ACCEL_BIAS + i, ACCEL_BIAS + i)] = s.accel_bias_walk.powi(2) * dt;
        }
        self.covariance = phi * self.covariance * phi.transpose() + q;
    }

    /// The accelerometer as gravity: `f = Rᵀ·(0, 0, g) + b_a + noise`.
    fn gravity_update(&mut self, dt: f64, f: &Vector3<f64>) -> Update {
        let s = self.settings;
        let r_t = self.attitude.inverse().to_rotation_matrix().into_inner();
        let up = Vector3::z();
        let predicted = r_t * up * s.gravity_m_s2 + self.accel_bias;
        let innovation = f - predicted;
        // f(δθ) = Rᵀ·exp(−[δθ×])·g·ẑ ≈ Rᵀ·(g·ẑ + g·ẑ × δθ): ∂f/∂δθ = g·Rᵀ·[ẑ×].
        let mut h = SMatrix::<f64, 3, 9>::zeros();
        h.fixed_view_mut::<3, 3>(0, THETA)
            .copy_from(&(r_t * up.cross_matrix() * s.gravity_m_s2));
        h.fixed_view_mut::<3, 3>(0, ACCEL_BIAS)
            .copy_from(&nalgebra::Matrix3::identity());
        let noise = nalgebra::Matrix3::identity() * (s.accel_noise.powi(2) / dt);
        let ph_t = self.covariance * h.transpose();
        let innovation_cov = h * ph_t + noise;
        let Some(inverse) = innovation_cov.try_inverse() else {
            return Update::Gated;
        };
        let nis = (innovation.transpose() * inverse * innovation)[(0, 0)];
        // A NaN NIS (a degenerate innovation) is gated too.
        if nis.is_nan() || nis > s.gate_nis {
            self.gated_for_s += dt;
            if self.gated_for_s > s.max_gated_s {
                // Drifted beyond what the covariance admits: widen the tilt so the references
                // pass the gate again.
                let widened = (5.0 * s.accel_noise / s.gravity_m_s2).max(0.05).powi(2);
                for i in 0..2 {
                    self.covariance[(i, i)] = self.covariance[(i, i)].max(widened);
                }
                self.gated_for_s = 0.0;
            }
            return Update::Gated;
        }
        self.gated_for_s = 0.0;
        let mut gain = ph_t * inverse;
        // Gravity cannot see the heading: it does not move it.
        gain.row_mut(THETA + 2).fill(0.0);
        self.correct(&(gain * innovation), &(gain * h), &gain, &noise);
        Update::Applied
    }

    /// The magnetometer's tilt-compensated heading: moves the heading and the gyro bias only.
    fn heading_update(&mut self, m: &Vector3<f64>) {
        let s = self.settings;
        let level = self.angles();
        let Some(measured) = yaw_from_magnetic_field(m, level.roll, level.pitch) else {
            return;
        };
        let innovation = wrap_pi(measured - level.yaw);
        if !self.heading_seen {
            // The first heading: taken as it is.
            self.attitude =
                UnitQuaternion::from_scaled_axis(Vector3::z() * innovation) * self.attitude;
            self.covariance[(2, 2)] = (5.0 * s.heading_noise).powi(2);
            for j in 0..9 {
                if j != 2 {
                    self.covariance[(2, j)] = 0.0;
                    self.covariance[(j, 2)] = 0.0;
                }
            }
            self.heading_seen = true;
            return;
        }
        let mut h = SMatrix::<f64, 1, 9>::zeros();
        h[(0, THETA + 2)] = 1.0;
        let noise = SMatrix::<f64, 1, 1>::new(s.heading_noise.powi(2));
        let ph_t = self.covariance * h.transpose();
        let variance = (h * ph_t)[(0, 0)] + noise[(0, 0)];
        if innovation * innovation / variance > s.heading_gate_nis {
            return;
        }
        let mut gain = ph_t / variance;
        for i in [THETA, THETA + 1, ACCEL_BIAS, ACCEL_BIAS + 1, ACCEL_BIAS + 2] {
            gain[(i, 0)] = 0.0;
        }
        let correction = gain * SMatrix::<f64, 1, 1>::new(innovation);
        self.correct(&correction, &(gain * h), &gain, &noise);
    }

    /// Applies the error-state correction `dx` and the Joseph-form covariance update of gain
    /// `gain` (`kh` = gain·H) with measurement noise `noise`.
    fn correct<const M: usize>(
        &mut self,
        dx: &Vector9,
        kh: &Matrix9,
        gain: &SMatrix<f64, 9, M>,
        noise: &SMatrix<f64, M, M>,
    ) {
        let theta = Vector3::new(dx[THETA], dx[THETA + 1], dx[THETA + 2]);
        self.attitude = UnitQuaternion::from_scaled_axis(theta) * self.attitude;
        self.gyro_bias += dx.fixed_rows::<3>(GYRO_BIAS);
        self.accel_bias += dx.fixed_rows::<3>(ACCEL_BIAS);
        let i_kh = Matrix9::identity() - kh;
        let p = i_kh * self.covariance * i_kh.transpose() + gain * noise * gain.transpose();
        self.covariance = (p + p.transpose()) * 0.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_from_euler;

    const G: f64 = STANDARD_GRAVITY;

    /// A still body with biased sensors: the filter learns both biases and holds the tilt.
    #[test]
    fn learns_the_biases_of_a_turning_body() {
        let gyro_bias = Vector3::new(0.004, -0.003, 0.002);
        let accel_bias = Vector3::new(0.03, -0.02, 0.01);
        let mut filter = Mekf::new(MekfSettings::default());
        let dt = 0.01;
        let mut worst_tilt: f64 = 0.0;
        for i in 0..30_000 {
            let t = i as f64 * dt;
            // Slow swings in all three angles: the body-frame bias and a nav-frame tilt part.
            let (r, p, y) = (
                0.5 * (0.2 * t).sin(),
                0.4 * (0.13 * t).sin(),
                2.0 * (0.07 * t).sin(),
            );
            let (dr, dp, dy) = (
                0.1 * (0.2 * t).cos(),
                0.052 * (0.13 * t).cos(),
                0.14 * (0.07 * t).cos(),
            );
            let q = quaternion_from_euler(r, p, y);
            let w = Vector3::new(
                dr - dy * p.sin(),
                dp * r.cos() + dy * r.sin() * p.cos(),
                -dp * r.sin() + dy * r.cos() * p.cos(),
            );
            let f = q.inverse() * Vector3::new(0.0, 0.0, G) + accel_bias;
            assert!(filter.update(t, &f, &(w + gyro_bias), None));
            if t > 200.0 {
                let a = filter.angles();
                worst_tilt = worst_tilt.max((a.roll - r).abs()).max((a.pitch - p).abs());
            }
        }
        assert!(
            (filter.accel_bias() - accel_bias).norm() < 0.003,
            "{}",
            filter.accel_bias()
        );
        assert!(
            (filter.gyro_bias() - gyro_bias).norm() < 2e-4,
            "{}",
            filter.gyro_bias()
        );
        assert!(
            worst_tilt.to_degrees() < 0.02,
            "{}°",
            worst_tilt.to_degrees()
        );
    }

    /// A forward acceleration of 3 m/s² for 2 s, level: gated, the tilt stays; the heading from
    /// the magnetometer is not touched by it either.
    #[test]
    fn an_acceleration_is_not_gravity() {
        let field_n = Vector3::new(0.0, 18.964, -46.962);
        let q = quaternion_from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let m = q.inverse() * field_n;
        let mut filter = Mekf::new(MekfSettings::default());
        let dt = 0.01;
        let mut worst: f64 = 0.0;
        for i in 0..1000 {
            let t = i as f64 * dt;
            let u = t - 4.0;
            let forward = if (0.0..2.0).contains(&u) {
                3.0 * (std::f64::consts::PI * u).sin()
            } else {
                0.0
            };
            let f = Vector3::new(forward, 0.0, G);
            assert!(filter.update(t, &f, &Vector3::zeros(), Some(&m)));
            if t > 1.0 {
                let a = filter.angles();
                worst = worst
                    .max(a.pitch.abs())
                    .max(wrap_pi(a.yaw - std::f64::consts::FRAC_PI_2).abs());
            }
        }
        assert!(worst.to_degrees() < 0.05, "worst {}°", worst.to_degrees());
    }

    /// Without a magnetometer, gravity updates never turn the attitude about the vertical: at
    /// rest (no gyro rotation) each step's change is a rotation about a horizontal axis, while
    /// the accelerometer's bias and noise keep the tilt corrections going.
    #[test]
    fn gravity_never_turns_the_heading() {
        let mut filter = Mekf::new(MekfSettings::default());
        let q = quaternion_from_euler(0.3, -0.2, 1.0);
        let f = q.inverse() * Vector3::new(0.0, 0.0, G);
        filter.update(0.0, &f, &Vector3::zeros(), None);
        let mut moved: f64 = 0.0;
        for i in 1..2000 {
            let wobble = Vector3::new(0.05, -0.03, 0.02) * if i % 3 == 0 { 1.0 } else { -0.5 };
            let before = filter.attitude();
            filter.update(i as f64 * 0.01, &(f + wobble), &Vector3::zeros(), None);
            let change = (filter.attitude() * before.inverse()).scaled_axis();
            assert!(change.z.abs() < 1e-12, "step {i}: {change}");
            moved = moved.max(change.norm());
        }
        assert!(moved > 1e-5, "the tilt was corrected ({moved})");
    }

    #[test]
    fn rejects_unusable_samples_without_changing_state() {
        let mut filter = Mekf::new(MekfSettings::default());
        let f = Vector3::new(0.0, 0.0, G);
        assert!(filter.update(0.0, &f, &Vector3::zeros(), None));
        let before = filter.attitude();
        assert!(!filter.update(
            0.01,
            &Vector3::new(f64::NAN, 0.0, G),
            &Vector3::zeros(),
            None
        ));
        assert!(!filter.update(0.01, &f, &Vector3::new(0.0, f64::INFINITY, 0.0), None));
        assert!(!filter.update(-1.0, &f, &Vector3::zeros(), None));
        assert!(!filter.update(0.02, &Vector3::zeros(), &Vector3::zeros(), None));
        assert_eq!(filter.attitude(), before);
    }
}

//! Complementary attitude filter, dissertation §5.3.
//!
//! Each angle is the gyro's integrated rate through a high-pass plus the accelerometer's (or, for
//! yaw, the magnetometer's) angle through a low-pass with the same time constant τ. Discretised by
//! backward Euler, eq. 5.18:
//!
//! `β̂_{k+1} = k·(β̂_k + T0·ω_k) + (1 − k)·β^A_k`, with `k = τ/(τ + T0)`.
//!
//! ω is the Euler-angle rate of the angle (for level flight, the body rate about its axis). The
//! optimum τ balances the accelerometer's white noise against the gyro's angle random walk,
//! eq. 5.17: `τ = v_VRW/(g·θ_ARW)`. Angles are blended through their wrapped difference, so roll
//! and yaw pass ±180° without a jump.
//!
//! [`ComplementaryFilter`] is eq. 5.18 on the rotation group rather than per Euler angle (so
//! large, fast, combined swings neither couple through the Euler rates nor meet their pitch
//! singularity), with an integral branch that learns the gyro bias and a gate that keeps linear
//! acceleration out of tilt and heading; see its documentation.

use nalgebra::{UnitQuaternion, Vector3};

use crate::attitude::{tilt_from_specific_force, wrap_pi, yaw_from_magnetic_field};

/// The blending gain of eq. 5.18 for time constant `tau_s` and step `t0_s`.
pub fn gain(tau_s: f64, t0_s: f64) -> f64 {
    tau_s / (tau_s + t0_s)
}

/// The optimal time constant of eq. 5.17: `v_VRW/(g·θ_ARW)`, with `accel_vrw` in m/s^(3/2) and
/// `gyro_arw` in rad/√s.
pub fn optimal_tau(accel_vrw: f64, gyro_arw: f64, g: f64) -> f64 {
    accel_vrw / (g * gyro_arw)
}

/// The angle error (rad, one sigma) left after filtering with `tau_s`, eq. 5.17:
/// `σ = √((τ/2)·(θ_ARW² + v_VRW²/(g²τ²)))`.
pub fn filtered_sigma(tau_s: f64, accel_vrw: f64, gyro_arw: f64, g: f64) -> f64 {
    ((tau_s / 2.0) * (gyro_arw.powi(2) + accel_vrw.powi(2) / (g * g * tau_s * tau_s))).sqrt()
}

/// One angle of eq. 5.18: the previous estimate advanced by the rate, pulled toward the
/// reference angle. Written through the wrapped difference, which equals
/// `k·predicted + (1−k)·reference` whenever no wrap occurs.
pub fn blend(previous: f64, rate: f64, reference: f64, t0_s: f64, k: f64) -> f64 {
    let predicted = previous + t0_s * rate;
    wrap_pi(predicted + (1.0 - k) * wrap_pi(reference - predicted))
}

/// Settings of [`ComplementaryFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplementarySettings {
    /// Time constant τ of the low- and high-pass pair, s.
    pub tau_s: f64,
    /// Time constant of the gyro-bias estimate: the integral branch of the feedback learns a
    /// constant gyro bias over about this long (it is the loop's slow pole, k_p/k_i), s.
    /// Long against τ, so the angles keep the first-order response of eq. 5.18.
    pub bias_tau_s: f64,
    /// Largest gyro bias the estimate may reach, rad/s (a bias beyond it is a fault, not
    /// something to learn).
    pub max_bias_rad_s: f64,
    /// Steps longer than this (a gap in the IMU stream) re-initialise from the references
    /// instead of integrating a rate over the gap, s.
    pub max_step_s: f64,
    /// Acceleration gate: when the accelerometer's gravity direction differs from the
    /// gyro-propagated one by more than this, the body is accelerating and the references are
    /// not blended in (neither tilt nor the magnetometer's heading, whose tilt compensation would
    /// carry the tilt error times the tangent of the magnetic dip, 2.5 at Kyiv), rad.
    pub accel_gate_rad: f64,
    /// After this long with every sample gated the filter is taken to have drifted: the
    /// references are blended in again, whatever they say, until they agree within half the
    /// gate, s.
    pub max_gated_s: f64,
}

/// The filter's time constant when nothing says otherwise, s: near the variance-optimal crossover
/// of an MPU-6050-grade IMU (eq. 5.17 gives 0.63 s for the dissertation's figures, L4906–4920).
pub const DEFAULT_TAU_S: f64 = 0.5;

impl Default for ComplementarySettings {
    fn default() -> Self {
        Self {
            tau_s: DEFAULT_TAU_S,
            // Sixty times τ at the default: the bias loop barely touches the angles' response,
            // and an MPU-6050's bias instability (0.002 °/s over ~100 s) is still followed.
            bias_tau_s: 30.0,
            // 5 °/s: ten times an uncalibrated MPU-6050's typical zero-rate offset at 25 °C.
            max_bias_rad_s: 5f64.to_radians(),
            max_step_s: 0.5,
            // Eight times an MPU-6050's per-sample tilt noise at 200 Hz (0.23°): noise is never
            // gated, an acceleration of 0.35 m/s² is.
            accel_gate_rad: 2f64.to_radians(),
            // Longer than a ground robot's turn (the simulator's longest is 10 s, whose 0.6 m/s² of
            // centripetal acceleration would otherwise come back in), short against the drift of
            // an MPU-6050's gyro (0.01 °/s: 0.2°).
            max_gated_s: 20.0,
        }
    }
}

/// Roll, pitch and yaw, rad.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Euler {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl Euler {
    /// The Z-Y-X angles of a body → ENU attitude.
    pub fn of(q: &UnitQuaternion<f64>) -> Self {
        let (roll, pitch, yaw) = q.euler_angles();
        Self { roll, pitch, yaw }
    }
}

/// The complementary filter's state.
///
/// The attitude is a quaternion, propagated by the gyro over each step with the rotation of the
/// step's mean rate and its coning term (exact to second order for rates sampled at instants),
/// and pulled toward the references by eq. 5.18's fraction 1 − k of their difference: tilt by
/// the rotation that takes the predicted gravity direction to the measured one, heading by the
/// tilt-compensated magnetometer's yaw difference about the vertical. The same corrections,
/// integrated, learn the gyro bias (a proportional-integral feedback; the proportional branch
/// alone is eq. 5.18). For small angles about level the angles follow eq. 5.18 exactly.
#[derive(Debug, Clone)]
pub struct ComplementaryFilter {
    settings: ComplementarySettings,
    attitude: UnitQuaternion<f64>,
    bias: Vector3<f64>,
    last_time_s: Option<f64>,
    last_rate: Vector3<f64>,
    /// How long every sample has been gated, s.
    gated_for_s: f64,
    /// Blending everything in until the references agree again (after `max_gated_s`).
    recovering: bool,
}

impl ComplementaryFilter {
    pub fn new(settings: ComplementarySettings) -> Self {
        Self {
            settings,
            attitude: UnitQuaternion::identity(),
            bias: Vector3::zeros(),
            last_time_s: None,
            last_rate: Vector3::zeros(),
            gated_for_s: 0.0,
            recovering: false,
        }
    }

    pub fn settings(&self) -> &ComplementarySettings {
        &self.settings
    }

    /// The current estimate; meaningless until [`Self::is_initialised`].
    pub fn angles(&self) -> Euler {
        Euler::of(&self.attitude)
    }

    /// The attitude, body → ENU.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.attitude
    }

    /// The estimated gyro bias, rad/s (subtract it from a reading).
    pub fn bias(&self) -> Vector3<f64> {
        self.bias
    }

    pub fn is_initialised(&self) -> bool {
        self.last_time_s.is_some()
    }

    /// Takes one IMU sample at `time_s` (specific force `f`, m/s², and angular rate `w`, rad/s,
    /// body FLU), with the newest magnetometer field `m` (µT, body) if there is a fresh one.
    /// Without `m`, yaw is the integrated gyro alone. Returns false, and changes nothing, when
    /// the sample is unusable (non-finite, no gravity direction, or time going backwards).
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
        let Some((roll_a, pitch_a)) = tilt_from_specific_force(f) else {
            return false;
        };
        let step = self.last_time_s.map(|last| time_s - last);
        if matches!(step, Some(dt) if dt <= 0.0) {
            return false;
        }
        match step {
            Some(t0) if t0 <= self.settings.max_step_s => self.step(t0, f, w, m),
            // First sample, or after a gap: start from the references.
            _ => {
                let yaw = m
                    .and_then(|m| yaw_from_magnetic_field(m, roll_a, pitch_a))
                    .unwrap_or_else(|| self.angles().yaw);
                self.attitude = UnitQuaternion::from_euler_angles(roll_a, pitch_a, yaw);
                self.gated_for_s = 0.0;
                self.recovering = false;
            }
        }
        self.last_rate = *w;
        self.last_time_s = Some(time_s);
        true
    }

    /// One step of `t0` seconds ending at a sample whose references are usable.
    fn step(&mut self, t0: f64, f: &Vector3<f64>, w: &Vector3<f64>, m: Option<&Vector3<f64>>) {
        // The step's rotation from the rates at its two ends: mean rate plus coning.
        let (w0, w1) = (self.last_rate - self.bias, w - self.bias);
        let rotation = (w0 + w1) * (0.5 * t0) + w0.cross(&w1) * (t0 * t0 / 12.0);
        let predicted = self.attitude * UnitQuaternion::from_scaled_axis(rotation);

        // The rotation (body frame) taking the predicted gravity direction to the measured one.
        let measured_up = f.normalize();
        let predicted_up = predicted.inverse_transform_vector(&Vector3::z());
        let cross = measured_up.cross(&predicted_up);
        let angle = cross.norm().atan2(measured_up.dot(&predicted_up));
        let tilt_error = if cross.norm() > 1e-12 {
            cross * (angle / cross.norm())
        } else {
            Vector3::zeros()
        };
        let s = &self.settings;
        if self.recovering && angle < 0.5 * s.accel_gate_rad {
            self.recovering = false;
        }
        let gated = angle > s.accel_gate_rad && !self.recovering;
        self.gated_for_s = if gated { self.gated_for_s + t0 } else { 0.0 };
        if self.gated_for_s > s.max_gated_s {
            self.recovering = true;
            self.gated_for_s = 0.0;
        }
        if gated {
            // The gyro alone: k = 1 in eq. 5.18.
            self.attitude = predicted;
            return;
        }
        let blend = 1.0 - gain(s.tau_s, t0);
        let tilted = predicted * UnitQuaternion::from_scaled_axis(tilt_error * blend);
        // Heading: the tilt-compensated field's yaw against the estimate's, about the vertical.
        let level = Euler::of(&tilted);
        let heading_error = m
            .and_then(|m| yaw_from_magnetic_field(m, level.roll, level.pitch))
            .map_or(0.0, |yaw_m| wrap_pi(yaw_m - level.yaw));
        self.attitude =
            UnitQuaternion::from_scaled_axis(Vector3::z() * (heading_error * blend)) * tilted;
        // The integral branch: the corrections' rate, in body axes, is what the bias adds.
        let vertical = self.attitude.inverse_transform_vector(&Vector3::z());
        let error_rate = (tilt_error + vertical * heading_error) * (blend / t0);
        let ki_t0 = t0 / s.bias_tau_s;
        self.bias -= error_rate * ki_t0;
        let norm = self.bias.norm();
        if norm > s.max_bias_rad_s {
            self.bias *= s.max_bias_rad_s / norm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_from_euler;

    const G: f64 = 9.81;

    // Digest fusion-lns.md §7, T1: accelerometer-only tilt noise, Gemini CAS211/291, T0 = 10 ms.
    #[test]
    fn t1_accelerometer_only_tilt_noise() {
        let sigma_deg = (180.0 / std::f64::consts::PI) * 9.81e-4 / (9.81 * 0.01f64.sqrt());
        assert!((sigma_deg - 0.0572958).abs() < 1e-7);
    }

    // T2: optimal tau, its gain at T0 = 0.01 and the filtered sigma (eq. 5.17).
    #[test]
    fn t2_optimal_tau_gain_and_sigma() {
        let tau = optimal_tau(9.81e-4, 1.5961e-4, G);
        // The digest prints 0.626526; the exact quotient is 0.6265272.
        assert!((tau - 0.626526).abs() < 2e-6, "{tau}");
        assert!((gain(tau, 0.01) - 0.984290).abs() < 1e-6);
        let sigma = filtered_sigma(tau, 9.81e-4, 1.5961e-4, G);
        assert!((sigma - 1.26337e-4).abs() < 1e-9, "{sigma}");
        // The optimum is the minimum, and equals sqrt(theta*v/g).
        assert!((sigma - (1.5961e-4 * 9.81e-4 / G).sqrt()).abs() < 1e-12);
        assert!(filtered_sigma(tau * 1.2, 9.81e-4, 1.5961e-4, G) > sigma);
        assert!(filtered_sigma(tau / 1.2, 9.81e-4, 1.5961e-4, G) > sigma);
        // The digest's second example: theta = 0.05 deg/s/sqrt(Hz).
        let theta = 0.05f64.to_radians();
        let tau = optimal_tau(9.81e-4, theta, G);
        assert!((tau - 0.114592).abs() < 1e-6);
        assert!((gain(tau, 0.01) - 0.919738).abs() < 1e-6);
        assert!((filtered_sigma(tau, 9.81e-4, theta, G).to_degrees() - 0.016926).abs() < 1e-6);
    }

    // T3: step response of eq. 5.18 with zero rate and a unit reference: 1 - k^n. The digest's
    // n = 10 value (0.146455) is 6e-6 above 1 - k^10 for its own k (0.1464487 with the exact k,
    // 0.1464465 with k rounded to 0.984290), so it is checked to 1e-5 and the formula exactly.
    #[test]
    fn t3_step_response_of_eq_5_18() {
        let k = gain(optimal_tau(9.81e-4, 1.5961e-4, G), 0.01);
        let mut beta = 0.0;
        let mut out = vec![];
        for _ in 0..10 {
            beta = blend(beta, 0.0, 1.0, 0.01, k);
            out.push(beta);
        }
        assert!((out[0] - 0.015711).abs() < 1e-6, "{}", out[0]);
        assert!((out[9] - 0.146455).abs() < 1e-5, "{}", out[9]);
        assert!((out[9] - (1.0 - k.powi(10))).abs() < 1e-12);
    }

    #[test]
    fn blending_crosses_the_wrap_without_a_jump() {
        let near_pi = std::f64::consts::PI - 0.01;
        let out = blend(near_pi, 0.0, -near_pi, 0.01, 0.9);
        // The reference is 0.02 rad away across the wrap, not 2π - 0.02.
        assert!(wrap_pi(out - near_pi).abs() < 0.003, "{out}");
    }

    /// Tracks a slow roll-pitch-yaw motion with exact sensors within a small error.
    #[test]
    fn tracks_a_slow_rotation_with_exact_sensors() {
        let field_n = Vector3::new(0.0, 18.964, -46.962);
        let truth = |t: f64| {
            (
                0.4 * (0.5 * t).sin(),
                0.3 * (0.3 * t).sin(),
                0.8 * (0.2 * t).sin(),
            )
        };
        let rates = |t: f64| {
            (
                0.2 * (0.5 * t).cos(),
                0.09 * (0.3 * t).cos(),
                0.16 * (0.2 * t).cos(),
            )
        };
        let mut filter = ComplementaryFilter::new(ComplementarySettings::default());
        let dt = 0.005;
        let mut worst: f64 = 0.0;
        for i in 0..4000 {
            let t = i as f64 * dt;
            let (r, p, y) = truth(t);
            let (dr, dp, dy) = rates(t);
            let q = quaternion_from_euler(r, p, y);
            let f = q.inverse() * Vector3::new(0.0, 0.0, G);
            let m = q.inverse() * field_n;
            // Body rate from the Euler rates.
            let w = Vector3::new(
                dr - dy * p.sin(),
                dp * r.cos() + dy * r.sin() * p.cos(),
                -dp * r.sin() + dy * r.cos() * p.cos(),
            );
            assert!(filter.update(t, &f, &w, Some(&m)));
            let a = filter.angles();
            worst = worst
                .max((a.roll - r).abs())
                .max((a.pitch - p).abs())
                .max(wrap_pi(a.yaw - y).abs());
        }
        assert!(
            worst.to_degrees() < 0.05,
            "worst error {}°",
            worst.to_degrees()
        );
    }

    /// A forward acceleration of 1 m/s² for 4 s, level and heading north: the accelerometer
    /// alone would pitch the filter by 5.8° and the tilt-compensated heading swing by 5.8° times
    /// the dip's tangent; the gate keeps both on the gyro.
    #[test]
    fn an_acceleration_moves_neither_tilt_nor_heading() {
        let field_n = Vector3::new(0.0, 18.964, -46.962);
        let q = quaternion_from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let m = q.inverse() * field_n;
        let mut filter = ComplementaryFilter::new(ComplementarySettings::default());
        let dt = 0.005;
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let t = i as f64 * dt;
            let forward = if (2.0..6.0).contains(&t) { 1.0 } else { 0.0 };
            let f = Vector3::new(forward, 0.0, G);
            assert!(filter.update(t, &f, &Vector3::zeros(), Some(&m)));
            let a = filter.angles();
            if t > 1.0 {
                worst = worst
                    .max(a.pitch.abs())
                    .max(wrap_pi(a.yaw - std::f64::consts::FRAC_PI_2).abs());
            }
        }
        assert!(worst.to_degrees() < 0.2, "worst {}°", worst.to_degrees());
    }

    #[test]
    fn rejects_unusable_samples_without_changing_state() {
        let mut filter = ComplementaryFilter::new(ComplementarySettings::default());
        let f = Vector3::new(0.0, 0.0, G);
        assert!(filter.update(0.0, &f, &Vector3::zeros(), None));
        let before = filter.angles();
        assert!(!filter.update(
            0.01,
            &Vector3::new(f64::NAN, 0.0, G),
            &Vector3::zeros(),
            None
        ));
        assert!(!filter.update(0.01, &f, &Vector3::new(0.0, f64::INFINITY, 0.0), None));
        assert!(!filter.update(-1.0, &f, &Vector3::zeros(), None));
        assert!(!filter.update(0.02, &Vector3::zeros(), &Vector3::zeros(), None));
        assert_eq!(filter.angles(), before);
    }
}

//! A small deterministic simulator for the error-state filter's tests: a ground robot's
//! trajectory with stops, and MPU-6050-grade IMU, magnetometer and GNSS readings of it. No I/O.
//!
//! The trajectory is a figure of eight (120 s per lap, up to 3.3 m/s) with the nose along the
//! path, gentle terrain roll and pitch, and a small vertical wave. Stops are made by slowing
//! the trajectory's own clock τ(t) to zero and back with cosine ramps, so the robot really
//! stands still (every derivative vanishes) during the hold.
//!
//! The IMU sample of a step is the exact mean rate and mean specific force over the step
//! (delta-angle and delta-velocity, as the MPU-6050's internal filter delivers), so the filter
//! sees sensor errors only (and drive vibration while moving, see `vibration`): white noise and bias (constant plus random walk) at the densities
//! of `ErrorStateSettings::default()`, then 16-bit quantisation at ±2 g and ±250 °/s.

#![allow(dead_code)]

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use shmfusion_estimators::error_state::ImuNoise;

pub const GRAVITY: f64 = shmfusion_estimators::STANDARD_GRAVITY;
/// The Earth's field at Kyiv in ENU, µT (north and down).
pub const EARTH_FIELD_UT: Vector3<f64> = Vector3::new(0.0, 18.964, -46.962);

/// A stop: the clock starts slowing at `start_s`, stands still for `hold_s` after a `RAMP_S`
/// ramp, and takes another `RAMP_S` to get back to speed.
#[derive(Debug, Clone, Copy)]
pub struct Stop {
    pub start_s: f64,
    pub hold_s: f64,
}

const RAMP_S: f64 = 1.0;

/// The true pose and velocity at one time.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    pub attitude: UnitQuaternion<f64>,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
}

#[derive(Debug, Clone)]
pub struct Trajectory {
    stops: Vec<Stop>,
}

impl Trajectory {
    /// A trajectory that stands still for `initial_rest_s` and then drives, stopping at
    /// `stops`.
    pub fn new(initial_rest_s: f64, stops: &[Stop]) -> Self {
        let mut all = vec![Stop {
            start_s: -RAMP_S,
            hold_s: initial_rest_s,
        }];
        all.extend_from_slice(stops);
        Self { stops: all }
    }

    /// The trajectory's clock: t minus the time lost in stops.
    fn clock(&self, t: f64) -> f64 {
        let k = RAMP_S / std::f64::consts::PI / 2.0;
        let lost: f64 = self
            .stops
            .iter()
            .map(|s| {
                let u = t - s.start_s;
                let w = std::f64::consts::PI / RAMP_S;
                if u <= 0.0 {
                    0.0
                } else if u < RAMP_S {
                    u / 2.0 - k * (w * u).sin()
                } else if u < RAMP_S + s.hold_s {
                    RAMP_S / 2.0 + (u - RAMP_S)
                } else if u < 2.0 * RAMP_S + s.hold_s {
                    let v = u - RAMP_S - s.hold_s;
                    RAMP_S / 2.0 + s.hold_s + v / 2.0 + k * (w * v).sin()
                } else {
                    RAMP_S + s.hold_s
                }
            })
            .sum();
        t - lost
    }

    /// Pose as a function of the trajectory's clock.
    fn pose(tau: f64) -> (UnitQuaternion<f64>, Vector3<f64>) {
        let w = std::f64::consts::TAU / 120.0;
        let position = Vector3::new(
            60.0 * (w * tau).sin(),
            40.0 * (2.0 * w * tau).sin(),
            0.5 * (0.3 * tau).sin(),
        );
        let yaw = (80.0 * w * (2.0 * w * tau).cos()).atan2(60.0 * w * (w * tau).cos());
        let roll = 4f64.to_radians() * (0.9 * tau).sin();
        let pitch = 3f64.to_radians() * (0.6 * tau + 0.5).sin();
        (
            UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            position,
        )
    }

    pub fn truth(&self, t: f64) -> Truth {
        let h = 1e-4;
        let (attitude, position) = Self::pose(self.clock(t));
        let ahead = Self::pose(self.clock(t + h)).1;
        let behind = Self::pose(self.clock(t - h)).1;
        Truth {
            attitude,
            position,
            velocity: (ahead - behind) / (2.0 * h),
        }
    }
}

/// Draws Gaussian noise from a seeded generator.
pub struct Noise(ChaCha8Rng);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }

    pub fn normal(&mut self, sigma: f64) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.0);
        z * sigma
    }

    pub fn vector(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(sigma), self.normal(sigma), self.normal(sigma))
    }
}

/// Rounds to the sensor's least significant bit.
fn quantise(v: Vector3<f64>, lsb: f64) -> Vector3<f64> {
    v.map(|x| (x / lsb).round() * lsb)
}

/// An MPU-6050 with fixed residual biases that then walk.
pub struct Mpu6050 {
    pub noise_model: ImuNoise,
    pub gyro_bias: Vector3<f64>,
    pub accel_bias: Vector3<f64>,
}

/// One IMU sample: (gyro rad/s, specific force m/s²).
pub type ImuSample = (Vector3<f64>, Vector3<f64>);

impl Mpu6050 {
    /// Residual biases after a start-up calibration: 0.1–0.2 °/s and 1.5–3 mg.
    pub fn calibrated() -> Self {
        Self {
            noise_model: ImuNoise::default(),
            gyro_bias: Vector3::new(0.2, -0.15, 0.1).map(f64::to_radians),
            accel_bias: Vector3::new(0.02, -0.015, 0.03),
        }
    }

    /// The sample covering the step from `from` (at `t0`) to `to` (at `t0 + dt`).
    pub fn sample(
        &mut self,
        t0: f64,
        from: &Truth,
        to: &Truth,
        dt: f64,
        noise: &mut Noise,
    ) -> ImuSample {
        let rate = (from.attitude.inverse() * to.attitude).scaled_axis() / dt;
        let middle = from.attitude * UnitQuaternion::from_scaled_axis(rate * (dt / 2.0));
        let acceleration = (to.velocity - from.velocity) / dt;
        let force = middle.inverse() * (acceleration + Vector3::new(0.0, 0.0, GRAVITY));
        let n = self.noise_model;
        self.gyro_bias += noise.vector(n.gyro_bias_walk * dt.sqrt());
        self.accel_bias += noise.vector(n.accel_bias_walk * dt.sqrt());
        let (gyro_shake, accel_shake) = vibration(t0, to.velocity.norm());
        let gyro =
            rate + gyro_shake + self.gyro_bias + noise.vector(n.gyro_noise_density / dt.sqrt());
        let accel =
            force + accel_shake + self.accel_bias + noise.vector(n.accel_noise_density / dt.sqrt());
        (
            quantise(gyro, (1.0 / 131.0f64).to_radians()),
            quantise(accel, GRAVITY / 16384.0),
        )
    }
}

/// Drive vibration of a robot moving at `speed_m_s`: at 3 m/s, 0.4 m/s² at 8 Hz vertically,
/// 0.2 m/s² at 5.3 Hz fore-aft, 1 °/s at 11 Hz in roll and 0.7 °/s at 7 Hz in pitch; none at
/// rest. The trajectory leaves this motion out: its amplitude is below 0.2 mm and 0.02°.
fn vibration(t: f64, speed_m_s: f64) -> (Vector3<f64>, Vector3<f64>) {
    let s = (speed_m_s / 3.0).min(1.5);
    let wave = |amplitude: f64, hz: f64| s * amplitude * (std::f64::consts::TAU * hz * t).sin();
    (
        Vector3::new(
            wave(1f64.to_radians(), 11.0),
            wave(0.7f64.to_radians(), 7.0),
            0.0,
        ),
        Vector3::new(wave(0.2, 5.3), 0.0, wave(0.4, 8.0)),
    )
}

/// A calibrated magnetometer reading of `truth` with 0.3 µT noise per axis.
pub fn magnetometer(truth: &Truth, noise: &mut Noise) -> Vector3<f64> {
    truth.attitude.inverse() * EARTH_FIELD_UT + noise.vector(0.3)
}

/// A GNSS fix of `truth` with the dissertation's Table 2.1 budget, 6.3 m and 0.09 m/s per
/// axis, the position error a first-order Markov process of 100 s correlation time (advanced by
/// `dt_s` in `error`, as a receiver's atmosphere terms change) plus 0.5 m of fix-to-fix noise.
pub fn gnss(
    truth: &Truth,
    noise: &mut Noise,
    error: &mut Vector3<f64>,
    dt_s: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let phi = (-dt_s / 100.0).exp();
    *error = *error * phi + noise.vector(6.3 * (1.0 - phi * phi).sqrt());
    (
        truth.position + *error + noise.vector(0.5),
        truth.velocity + noise.vector(0.09),
    )
}

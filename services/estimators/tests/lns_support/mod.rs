//! A small deterministic IMU simulator for the estimators' accuracy tests, standing in for the
//! `shmfusion-sim` crate until it lands: a smooth trajectory (speed and Z-Y-X attitude as
//! functions of time, no side-slip), its exact specific force and body rate, and MPU-6050-grade
//! errors on top.
//!
//! Errors (per axis): white noise at the seed's measured gyro density 0.009145 °/s/√Hz (§6.3.5)
//! and the datasheet accelerometer density 400 µg/√Hz; constant residual biases of the size the
//! seed's own calibration leaves (0.01 °/s, Table 6.8 at 0 °/s; 0.005 m/s², Table 6.5 at 0°)
//! with signs drawn from the seed; quantisation to the ±2 g / ±250 °/s LSB.

#![allow(dead_code)]

use nalgebra::{UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub const G: f64 = 9.80665;

/// A trajectory: forward speed (m/s) and roll, pitch, yaw (rad) as functions of time.
pub struct Trajectory {
    pub speed: fn(f64) -> f64,
    pub euler: fn(f64) -> (f64, f64, f64),
}

/// One simulated IMU sample with the truth at its time.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub specific_force: Vector3<f64>,
    pub angular_rate: Vector3<f64>,
    pub euler: (f64, f64, f64),
    pub position_en: Vector2<f64>,
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Time the robot stands still before it moves, s (the filters initialise while it does).
pub const REST_S: f64 = 1.5;

/// Time since the robot started moving.
fn moving(t: f64) -> f64 {
    (t - REST_S).max(0.0)
}

/// Straight line: level, heading 0.3 rad, speeding up smoothly to 1.5 m/s over 4 s.
pub fn straight() -> Trajectory {
    Trajectory {
        speed: |t| 1.5 * smoothstep(moving(t) / 4.0),
        euler: |_| (0.0, 0.0, 0.3),
    }
}

/// Manoeuvring: weaving turns of up to 70° while the speed swings 0.5–1.5 m/s, on a floor that
/// tilts the robot by up to 2–3°. Starts from rest (every rate zero as it sets off).
pub fn manoeuvring() -> Trajectory {
    Trajectory {
        speed: |t| {
            let t = moving(t);
            smoothstep(t / 2.0) * (1.0 + 0.5 * (0.4 * t).sin())
        },
        euler: |t| {
            let t = moving(t);
            (
                0.02 * (1.0 - (0.9 * t).cos()),
                0.015 * (1.0 - (0.7 * t).cos()),
                0.6 * (1.0 - (0.5 * t).cos()) + 0.1 * t * smoothstep(t / 2.0),
            )
        },
    }
}

fn attitude(traj: &Trajectory, t: f64) -> UnitQuaternion<f64> {
    let (r, p, y) = (traj.euler)(t);
    UnitQuaternion::from_euler_angles(r, p, y)
}

fn velocity(traj: &Trajectory, t: f64) -> Vector3<f64> {
    attitude(traj, t) * Vector3::x() * (traj.speed)(t)
}

/// The exact specific force and body rate at `t` (central differences, h = 1e-5 s).
pub fn exact_imu(traj: &Trajectory, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let h = 1e-5;
    let a_nav = (velocity(traj, t + h) - velocity(traj, t - h)) / (2.0 * h);
    let q = attitude(traj, t);
    let f = q.inverse() * (a_nav + Vector3::new(0.0, 0.0, G));
    let (r, p, _) = (traj.euler)(t);
    let (r1, p1, y1) = (traj.euler)(t + h);
    let (r0, p0, y0) = (traj.euler)(t - h);
    let (dr, dp, dy) = (
        (r1 - r0) / (2.0 * h),
        (p1 - p0) / (2.0 * h),
        (y1 - y0) / (2.0 * h),
    );
    let w = Vector3::new(
        dr - dy * p.sin(),
        dp * r.cos() + dy * r.sin() * p.cos(),
        -dp * r.sin() + dy * r.cos() * p.cos(),
    );
    (f, w)
}

/// MPU-6050-grade sensor errors.
pub struct Mpu6050 {
    rng: ChaCha8Rng,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
}

pub const GYRO_DENSITY: f64 = 0.009145 * std::f64::consts::PI / 180.0;
pub const ACCEL_DENSITY: f64 = 400e-6 * G;
const GYRO_LSB: f64 = std::f64::consts::PI / 180.0 / 131.0;
const ACCEL_LSB: f64 = G / 16384.0;

impl Mpu6050 {
    pub fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut sign = || if rng.random::<bool>() { 1.0 } else { -1.0 };
        let gyro_bias = Vector3::new(sign(), sign(), sign()) * 0.01f64.to_radians();
        let accel_bias = Vector3::new(sign(), sign(), sign()) * 0.005;
        Self {
            rng,
            gyro_bias,
            accel_bias,
        }
    }

    fn measure(
        &mut self,
        exact: &Vector3<f64>,
        bias: &Vector3<f64>,
        sigma: f64,
        lsb: f64,
    ) -> Vector3<f64> {
        let noise = Normal::new(0.0, sigma).expect("finite sigma");
        exact.zip_map(bias, |x, b| {
            let v = x + b + noise.sample(&mut self.rng);
            (v / lsb).round() * lsb
        })
    }
}

/// `duration_s` of samples at `rate_hz` along `traj` with `sensor` errors (exact if `None`).
pub fn simulate(
    traj: &Trajectory,
    duration_s: f64,
    rate_hz: f64,
    mut sensor: Option<Mpu6050>,
) -> Vec<Sample> {
    let dt = 1.0 / rate_hz;
    let steps = (duration_s * rate_hz).round() as usize;
    let mut position = Vector3::zeros();
    let mut out = Vec::with_capacity(steps + 1);
    for i in 0..=steps {
        let t = i as f64 * dt;
        if i > 0 {
            // Simpson over the step, exact enough for smooth motion.
            let t0 = t - dt;
            position +=
                (velocity(traj, t0) + 4.0 * velocity(traj, t0 + 0.5 * dt) + velocity(traj, t)) * dt
                    / 6.0;
        }
        let (f, w) = exact_imu(traj, t);
        let (f, w) = match sensor.as_mut() {
            Some(s) => {
                let (gb, ab) = (s.gyro_bias, s.accel_bias);
                (
                    s.measure(&f, &ab, ACCEL_DENSITY * rate_hz.sqrt(), ACCEL_LSB),
                    s.measure(&w, &gb, GYRO_DENSITY * rate_hz.sqrt(), GYRO_LSB),
                )
            }
            None => (f, w),
        };
        out.push(Sample {
            t,
            specific_force: f,
            angular_rate: w,
            euler: (traj.euler)(t),
            position_en: position.xy(),
        });
    }
    out
}

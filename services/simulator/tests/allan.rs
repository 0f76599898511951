//! The simulated noise has the configured figures: a long static record of the MPU-6050 preset,
//! run through the overlapping Allan deviation of `shmfusion-analysis`, gives back each axis's
//! white-noise density N and bias instability B within 10 %.
//!
//! The model σ²(τ) = N²/τ + q²·g(τ/τ_C) + K²τ/3 is linear in N², q², K², so it is fitted by
//! weighted least squares over every cluster time (weights: independent differences / σ⁴, i.e.
//! relative errors), with the Markov process's Allan shape
//! g(x) = (2/x)·[1 − (3 − 4e^(−x) + e^(−2x))/(2x)] and the configured correlation time τ_C.
//! The bias instability follows as B = q/(1.618·0.664): the hump's peak, 0.618·q, is the flat
//! level 0.664·B by construction ([`NoiseFigures::markov_sigma`]).
//!
//! 50 000 s at 10 Hz: the hump (τ ≈ 127 s) lies under ~400 cluster times; one fixed seed keeps
//! the test reproducible. The random walk K is fitted too and printed, not asserted: the record
//! is too short for 10 % on it (its term only dominates beyond ~5000 s).

use nalgebra::{Matrix3, Vector3};
use shmfusion_analysis::allan::overlapping::DEFAULT_LEVEL_CAPACITY;
use shmfusion_analysis::allan::{AllanPoint, Overlapping};
use shmfusion_sim::noise::{NoiseFigures, FLICKER_FLOOR_RATIO, MARKOV_PEAK_RATIO};
use shmfusion_sim::presets::mpu6050;
use shmfusion_sim::{Preset, RigSensor, Scenario, SensorSample, Simulation};

const RATE_HZ: f64 = 2.0;
const DURATION_S: f64 = 200_000.0;

/// Allan variance of a unit-variance first-order Markov process at τ = x·τ_C.
fn markov_shape(x: f64) -> f64 {
    (2.0 / x) * (1.0 - (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()) / (2.0 * x))
}

/// (N, q, K) fitted to the points.
fn fit(points: &[AllanPoint], correlation_s: f64) -> (f64, f64, f64) {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for p in points {
        let var = p.adev * p.adev;
        let basis = Vector3::new(
            1.0 / p.tau_s,
            markov_shape(p.tau_s / correlation_s),
            p.tau_s / 3.0,
        );
        let weight = p.independent / (var * var);
        normal += weight * basis * basis.transpose();
        rhs += weight * var * basis;
    }
    let c = normal
        .lu()
        .solve(&rhs)
        .expect("the three terms are independent");
    let root = |x: f64| x.max(0.0).sqrt();
    (root(c.x), root(c.y), root(c.z))
}

fn check(what: &str, measured: f64, configured: f64) {
    let error = measured / configured - 1.0;
    eprintln!(
        "{what}: configured {configured:.4e}, measured {measured:.4e} ({:+.1} %)",
        100.0 * error
    );
    assert!(error.abs() < 0.10, "{what}: {measured:e} vs {configured:e}");
}

#[test]
fn a_static_record_gives_back_the_configured_density_and_bias_instability() {
    let rig = vec![RigSensor {
        name: "imu".to_string(),
        rate_hz: RATE_HZ,
        settings: Preset::Mpu6050.settings(),
    }];
    let simulation = Simulation::new(
        Scenario::Static.trajectory(2018),
        rig,
        2018,
        false,
        DURATION_S,
    );
    let mut estimators: Vec<Overlapping> = (0..6)
        .map(|_| Overlapping::new(1.0 / RATE_HZ, 10, DEFAULT_LEVEL_CAPACITY))
        .collect();
    for record in simulation {
        let SensorSample::Imu(sample) = record.measurement else {
            unreachable!("an IMU-only rig")
        };
        let values = sample
            .angular_rate_rad_s
            .into_iter()
            .chain(sample.specific_force_m_s2);
        for (estimator, y) in estimators.iter_mut().zip(values) {
            estimator.push(y);
        }
    }
    let preset = mpu6050();
    let configured: Vec<NoiseFigures> = preset
        .gyro
        .noise
        .into_iter()
        .chain(preset.accel.noise)
        .collect();
    for (i, (estimator, figures)) in estimators.into_iter().zip(configured).enumerate() {
        let points = estimator.finish();
        let axis = [
            "gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z",
        ][i];
        let (n, q, k) = fit(&points, figures.bias_correlation_s);
        check(&format!("{axis} N"), n, figures.white_density);
        let b = q / (MARKOV_PEAK_RATIO * FLICKER_FLOOR_RATIO);
        check(&format!("{axis} B"), b, figures.bias_instability);
        eprintln!(
            "{axis} K: configured {:.3e}, fitted {k:.3e}",
            figures.random_walk
        );
    }
}

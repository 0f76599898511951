//! One step of each estimator. `cargo bench -p shmfusion-estimators --bench step`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;

use shmfusion_estimators::complementary::{ComplementaryFilter, ComplementarySettings};
use shmfusion_estimators::gravity_kf::{GravityKf, GravityKfSettings};
use shmfusion_estimators::grouped_average::{grouped_motion, GroupedSettings};
use shmfusion_estimators::lns::model::Kinematics;
use shmfusion_estimators::lns::{LnsFilter, LnsSettings};
use shmfusion_estimators::prefilter::{
    ClosestPair, DiagnosticFilter, DiagnosticSettings, MovingMedian,
};
use shmfusion_estimators::range::{Rangefinder, RangefinderSettings};

const G: f64 = 9.80665;

/// Samples in the ring [`imu`] cycles through.
const RING: usize = 1024;

/// A slowly turning, slightly tilted IMU sample for step `i`, from a ring computed once: the
/// five sines of a fresh sample cost about as much as a complementary step, and would be timed
/// with it.
fn imu(i: u64) -> (Vector3<f64>, Vector3<f64>) {
    static SAMPLES: std::sync::OnceLock<Vec<(Vector3<f64>, Vector3<f64>)>> =
        std::sync::OnceLock::new();
    let ring = SAMPLES.get_or_init(|| {
        (0..RING)
            .map(|k| {
                let t = k as f64 * 0.01;
                let f = Vector3::new(0.3 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), G);
                let w = Vector3::new(0.01 * t.sin(), -0.02 * t.cos(), 0.2 * (0.4 * t).sin());
                (f, w)
            })
            .collect()
    });
    ring[i as usize % RING]
}

fn lns(c: &mut Criterion) {
    for kinematics in [Kinematics::Seed, Kinematics::Exact] {
        let mut filter = LnsFilter::new(LnsSettings {
            kinematics,
            initial_samples: 1,
            ..Default::default()
        });
        let (f, w) = imu(0);
        filter.update_imu(&f, &w).unwrap();
        let mut i = 1;
        c.bench_function(&format!("lns predict+update ({kinematics:?})"), |b| {
            b.iter(|| {
                let (f, w) = imu(i);
                i += 1;
                black_box(filter.step(black_box(0.01), &f, &w)).ok()
            })
        });
    }
}

fn gravity(c: &mut Criterion) {
    let mut filter = GravityKf::new(GravityKfSettings::default());
    filter.update_accel(&Vector3::new(0.0, 0.0, G)).unwrap();
    let mut i = 1;
    c.bench_function("gravity kf predict+update", |b| {
        b.iter(|| {
            let (f, w) = imu(i);
            i += 1;
            filter.predict(black_box(0.01), &w).ok();
            black_box(filter.update_accel(&f)).ok()
        })
    });
}

fn complementary(c: &mut Criterion) {
    let mut filter = ComplementaryFilter::new(ComplementarySettings::default());
    let mut i = 0;
    c.bench_function("complementary update", |b| {
        b.iter(|| {
            let (f, w) = imu(i);
            i += 1;
            black_box(filter.update(i as f64 * 0.01, &f, &w, None))
        })
    });
}

fn prefilters(c: &mut Criterion) {
    let sample = |i: u64| (i as f64 * 0.1).sin() + if i.is_multiple_of(37) { 50.0 } else { 0.0 };
    let mut median = MovingMedian::new(2);
    let mut i = 0;
    c.bench_function("median k=5", |b| {
        b.iter(|| {
            i += 1;
            black_box(median.filter(sample(i))).ok()
        })
    });
    let mut diagnostic = DiagnosticFilter::new(DiagnosticSettings::default());
    c.bench_function("diagnostic filter", |b| {
        b.iter(|| {
            i += 1;
            black_box(diagnostic.filter(sample(i))).ok()
        })
    });
    let mut pair = ClosestPair::new();
    c.bench_function("threshold-less k=3", |b| {
        b.iter(|| {
            i += 1;
            black_box(pair.filter(sample(i))).ok()
        })
    });
}

fn ultrasonic(c: &mut Criterion) {
    let mut rangefinder = Rangefinder::new(RangefinderSettings::default());
    c.bench_function("compensated range", |b| {
        b.iter(|| black_box(rangefinder.range(black_box(10_000))).ok())
    });
    let codes: Vec<f64> = (0..24).map(|i| (i * i) as f64).collect();
    let settings = GroupedSettings::default();
    c.bench_function("grouped motion m=24", |b| {
        b.iter(|| black_box(grouped_motion(black_box(&codes), &settings)).ok())
    });
}

criterion_group!(benches, lns, gravity, complementary, prefilters, ultrasonic);
criterion_main!(benches);

//! One step of the error-state filter: a predict, and each kind of update, from a filter that
//! has been running at rest with GNSS and magnetometer for 10 s (so its covariance is a
//! realistic full matrix, not the diagonal it starts with).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::Vector3;
use shmfusion_estimators::error_state::{ErrorStateEkf, ErrorStateSettings};
use std::hint::black_box;

const FIELD_UT: Vector3<f64> = Vector3::new(0.0, 18.964, -46.962);

fn running_filter() -> ErrorStateEkf {
    let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
    let level = Vector3::new(0.01, -0.02, 9.80665);
    let gyro = Vector3::new(1e-3, -2e-3, 5e-4);
    filter.align(&level, Some(&FIELD_UT)).unwrap();
    for k in 0..1000 {
        filter.predict(0.01, &gyro, &level).unwrap();
        if k % 20 == 0 {
            filter
                .update_gnss(&Vector3::new(0.5, -0.3, 0.1), Some(&Vector3::zeros()))
                .unwrap();
        }
        if k % 10 == 0 {
            filter.update_magnetometer(&FIELD_UT).unwrap();
        }
    }
    filter
}

fn bench(c: &mut Criterion) {
    let start = running_filter();
    let gyro = Vector3::new(0.01, -0.02, 0.3);
    let accel = Vector3::new(0.3, -0.1, 9.7);

    c.bench_function("error_state/predict", |b| {
        let mut filter = start.clone();
        b.iter(|| {
            filter
                .predict(black_box(0.01), black_box(&gyro), black_box(&accel))
                .unwrap()
        })
    });

    // Updates change the state; each runs on a fresh copy (the copy is not timed).
    let mut update = |name: &str, f: fn(&mut ErrorStateEkf)| {
        c.bench_function(name, |b| {
            b.iter_batched_ref(|| start.clone(), f, BatchSize::SmallInput)
        });
    };
    update("error_state/update_gnss_position_velocity", |f| {
        let p = Vector3::new(1.0, -0.5, 0.2);
        black_box(f.update_gnss(black_box(&p), Some(&Vector3::new(0.05, 0.0, 0.0)))).unwrap();
    });
    update("error_state/update_gnss_position", |f| {
        let p = Vector3::new(1.0, -0.5, 0.2);
        black_box(f.update_gnss(black_box(&p), None)).unwrap();
    });
    update("error_state/update_magnetometer", |f| {
        black_box(f.update_magnetometer(black_box(&FIELD_UT))).unwrap();
    });
    update("error_state/update_zero_velocity", |f| {
        black_box(f.update_zero_velocity()).unwrap();
    });
    update("error_state/update_gravity", |f| {
        black_box(f.update_gravity()).unwrap();
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

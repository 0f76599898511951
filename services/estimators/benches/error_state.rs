//! One step of the error-state filter: a predict, and each kind of update, from a filter that
//! has been running at rest with GNSS and magnetometer for 10 s (so its covariance is a
//! realistic full matrix, not the diagonal it starts with).
//!
//! Every step is measured twice: in wall-clock time (criterion's default) and in the thread's
//! CPU time (`error_state_cpu/...`). The machines are shared; under load the wall-clock figure
//! includes the time the thread waited for a core, the CPU-time figure does not.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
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

/// CPU time of the calling thread (`CLOCK_THREAD_CPUTIME_ID`), in ns. Written here because
/// criterion has no CPU-time measurement of its own.
struct ThreadCpuTime;

fn thread_cpu_ns() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec for the call to write into.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

impl Measurement for ThreadCpuTime {
    type Intermediate = f64;
    type Value = f64;

    fn start(&self) -> f64 {
        thread_cpu_ns()
    }
    fn end(&self, start: f64) -> f64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, value: &f64) -> f64 {
        *value
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuNanoseconds
    }
}

struct CpuNanoseconds;

impl ValueFormatter for CpuNanoseconds {
    fn scale_values(&self, typical_ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_ns < 1e3 {
            (1.0, "ns (CPU)")
        } else {
            (1e-3, "µs (CPU)")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(&self, _: f64, _: &Throughput, values: &mut [f64]) -> &'static str {
        // No throughput is declared in this benchmark; leave the values as they are.
        let _ = values;
        "ns (CPU)"
    }
    fn scale_for_machines(&self, _: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn bench_wall(c: &mut Criterion) {
    bench(c, "error_state");
}

fn bench_cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench(c, "error_state_cpu");
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let start = running_filter();
    let gyro = Vector3::new(0.01, -0.02, 0.3);
    let accel = Vector3::new(0.3, -0.1, 9.7);

    c.bench_function(&format!("{group}/predict"), |b| {
        let mut filter = start.clone();
        b.iter(|| {
            filter
                .predict(black_box(0.01), black_box(&gyro), black_box(&accel))
                .unwrap()
        })
    });

    // Updates change the state; each runs on a fresh copy (the copy is not timed).
    let mut update = |name: &str, f: fn(&mut ErrorStateEkf)| {
        c.bench_function(&format!("{group}/{name}"), |b| {
            b.iter_batched_ref(|| start.clone(), f, BatchSize::SmallInput)
        });
    };
    update("update_gnss_position_velocity", |f| {
        let p = Vector3::new(1.0, -0.5, 0.2);
        black_box(f.update_gnss(black_box(&p), Some(&Vector3::new(0.05, 0.0, 0.0)))).unwrap();
    });
    update("update_gnss_position", |f| {
        let p = Vector3::new(1.0, -0.5, 0.2);
        black_box(f.update_gnss(black_box(&p), None)).unwrap();
    });
    update("update_magnetometer", |f| {
        black_box(f.update_magnetometer(black_box(&FIELD_UT))).unwrap();
    });
    update("update_zero_velocity", |f| {
        black_box(f.update_zero_velocity()).unwrap();
    });
    update("update_gravity", |f| {
        black_box(f.update_gravity()).unwrap();
    });
}

criterion_group!(wall, bench_wall);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench_cpu
}
criterion_main!(wall, cpu);

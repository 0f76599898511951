//! Engine behaviour: rates in sample time, determinism, rejection before the filters, status
//! flags, and the reset of an estimator whose state stops being finite.

use nalgebra::Vector3;

use super::*;

fn complementary(name: &str, rate_hz: f64) -> EstimatorSpec {
    EstimatorSpec {
        name: name.to_string(),
        rate_hz,
        method: Method::Complementary(ComplementaryConfig {
            tau_s: 0.5,
            attitude_variance: None,
            gravity_m_s2: crate::STANDARD_GRAVITY,
            accel_gate_rad: None,
            learn_gyro_bias: true,
        }),
    }
}

fn settings(estimators: Vec<EstimatorSpec>) -> EngineSettings {
    let mut settings = EngineSettings {
        estimators,
        ..Default::default()
    };
    settings.stale_after_s[Sensor::Imu.index()] = Some(stale_after_s(200.0));
    settings.stale_after_s[Sensor::Magnetometer.index()] = Some(stale_after_s(50.0));
    settings
}

fn imu(t_s: f64, roll: f64) -> Sample {
    Sample::Imu(ImuSample {
        t_s,
        specific_force: Vector3::new(0.0, 9.81 * roll.sin(), 9.81 * roll.cos()),
        angular_rate: Vector3::new(0.01, -0.02, 0.03),
        temperature_c: 25.0,
    })
}

fn mag(t_s: f64) -> Sample {
    Sample::Magnetometer(MagSample {
        t_s,
        field_ut: Vector3::new(18.0, 0.0, -45.0),
    })
}

/// 2 s of a 200 Hz IMU (rolled 0.2 rad) and a 50 Hz magnetometer, pushed and advanced the
/// way the daemon does: a few samples, then up to a tick.
fn run(engine: &mut Engine, samples: impl Fn(usize) -> Vec<Sample>) -> Vec<Output> {
    let mut out = Vec::new();
    engine.start(0.0);
    for i in 0..400 {
        for s in samples(i) {
            engine.push(s);
        }
        engine.advance_to(i as f64 * 0.005, &mut out);
    }
    out
}

fn normal(i: usize) -> Vec<Sample> {
    let t = i as f64 * 0.005 - 0.001;
    let mut v = vec![imu(t.max(0.0), 0.2)];
    if i.is_multiple_of(4) {
        v.push(mag(t.max(0.0)));
    }
    v
}

#[test]
fn each_estimator_runs_at_its_own_rate_in_sample_time() {
    let mut engine = Engine::new(&settings(vec![
        complementary("fast", 200.0),
        complementary("slow", 50.0),
    ]))
    .unwrap();
    let out = run(&mut engine, normal);
    let fast: Vec<_> = out.iter().filter(|o| o.estimator == 0).collect();
    let slow: Vec<_> = out.iter().filter(|o| o.estimator == 1).collect();
    // Ticks at 0, 5 ms, ..., 1.995 s and 0, 20 ms, ..., 1.98 s.
    assert_eq!(fast.len(), 400);
    assert_eq!(slow.len(), 100);
    for pair in slow.windows(2) {
        assert!((pair[1].estimate.t_s - pair[0].estimate.t_s - 0.02).abs() < 1e-9);
    }
    let last = slow.last().unwrap();
    assert!(
        (last.estimate.euler.roll - 0.2).abs() < 0.01,
        "{:?}",
        last.estimate.euler
    );
    let flags = last.status.sensor(Sensor::Imu);
    assert!(flags.used && !flags.stale && !flags.rejected);
    assert!(last.status.sensor(Sensor::Magnetometer).used);
}

#[test]
fn same_input_gives_the_same_output() {
    let specs = vec![complementary("a", 200.0), complementary("b", 30.0)];
    let first = run(&mut Engine::new(&settings(specs.clone())).unwrap(), normal);
    let second = run(&mut Engine::new(&settings(specs)).unwrap(), normal);
    assert_eq!(first, second);
}

#[test]
fn non_finite_and_implausible_samples_never_reach_an_estimator() {
    let mut engine = Engine::new(&settings(vec![complementary("c", 100.0)])).unwrap();
    let out = run(&mut engine, |i| {
        let mut v = normal(i);
        if i % 10 == 5 {
            let t = i as f64 * 0.005;
            v.push(Sample::Imu(ImuSample {
                t_s: t,
                specific_force: Vector3::new(f64::NAN, 0.0, 9.8),
                angular_rate: Vector3::zeros(),
                temperature_c: 0.0,
            }));
            v.push(Sample::Imu(ImuSample {
                t_s: t,
                specific_force: Vector3::new(0.0, 0.0, 9.8),
                angular_rate: Vector3::new(1e9, 0.0, 0.0),
                temperature_c: 0.0,
            }));
        }
        v
    });
    let counts = engine.sample_counts()[Sensor::Imu.index()];
    assert_eq!(counts.rejected, 80);
    assert_eq!(counts.accepted, 400);
    assert!(out.iter().all(|o| o.estimate.is_finite()));
    assert!(out.iter().any(|o| o.status.sensor(Sensor::Imu).rejected));
    let last = out.last().unwrap();
    assert!((last.estimate.euler.roll - 0.2).abs() < 0.01);
}

#[test]
fn a_silent_sensor_is_flagged_stale_and_not_used() {
    let mut engine = Engine::new(&settings(vec![complementary("c", 100.0)])).unwrap();
    // The magnetometer stops after 1 s.
    let out = run(&mut engine, |i| {
        let mut v = normal(i);
        if i >= 200 {
            v.retain(|s| s.sensor() == Sensor::Imu);
        }
        v
    });
    let at = |t: f64| {
        out.iter()
            .find(|o| (o.estimate.t_s - t).abs() < 1e-9)
            .unwrap()
            .status
            .sensor(Sensor::Magnetometer)
    };
    assert!(!at(0.9).stale && at(0.9).used);
    assert!(at(1.5).stale && !at(1.5).used);
    // A sensor that is not expected is never stale.
    assert!(!out.last().unwrap().status.sensor(Sensor::Gnss).stale);
}

#[test]
fn late_samples_are_dropped_and_counted() {
    let mut engine = Engine::new(&settings(vec![complementary("c", 100.0)])).unwrap();
    let mut out = Vec::new();
    engine.push(imu(0.0, 0.0));
    engine.advance_to(1.0, &mut out);
    engine.push(imu(0.5, 0.0));
    engine.advance_to(1.1, &mut out);
    assert_eq!(engine.sample_counts()[Sensor::Imu.index()].late, 1);
}

/// An estimator whose state turns non-finite.
struct Exploding(u32);

impl Estimator for Exploding {
    fn handle(&mut self, _: &Sample) -> Handled {
        self.0 += 1;
        Handled::Used
    }
    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let mut e = Estimate::attitude_only(t_s, Default::default(), Vector3::zeros());
        if self.0 == 3 {
            e.euler.roll = f64::NAN;
        }
        Some(e)
    }
}

#[test]
fn a_non_finite_state_is_never_output_and_resets_the_estimator() {
    let spec = EstimatorSpec {
        name: "x".into(),
        rate_hz: 100.0,
        method: Method::Test(|| Box::new(Exploding(0))),
    };
    let mut engine = Engine::new(&settings(vec![spec])).unwrap();
    let mut out = Vec::new();
    engine.start(0.0);
    // Samples 1, 2 and 3 (which explodes), then 1 and 2 of the fresh estimator.
    for i in 1..6 {
        let t = i as f64 * 0.01;
        engine.push(imu(t, 0.0));
        engine.advance_to(t, &mut out);
    }
    assert!(out.iter().all(|o| o.estimate.is_finite()));
    assert_eq!(engine.estimator_counts(0).unwrap().resets, 1);
    let flagged: Vec<_> = out.iter().filter(|o| o.status.diverged_reset).collect();
    assert_eq!(flagged.len(), 1);
    // Ticks at 0, 10, ..., 50 ms, less the one that exploded.
    assert_eq!(out.len(), 5);
}

#[test]
fn bad_settings_are_refused() {
    assert!(matches!(
        Engine::new(&settings(vec![complementary("a", 0.0)])),
        Err(EngineError::BadRate { .. })
    ));
    assert!(matches!(
        Engine::new(&settings(vec![
            complementary("a", 1.0),
            complementary("a", 2.0)
        ])),
        Err(EngineError::DuplicateName(_))
    ));
}

#[test]
fn a_pre_filter_removes_a_spike_before_the_estimators() {
    let spiky = |i: usize| {
        let mut v = normal(i);
        if i % 50 == 25 {
            if let Sample::Imu(imu) = &mut v[0] {
                // A plausible but false reading: within range, and turned by only 1.4° (inside
                // the complementary filter's 2° acceleration gate), so only the median catches it.
                let roll = 0.2 + 0.025f64;
                imu.specific_force = Vector3::new(0.0, 9.81 * roll.sin(), 9.81 * roll.cos());
            }
        }
        v
    };
    let plain = run(
        &mut Engine::new(&settings(vec![complementary("c", 200.0)])).unwrap(),
        spiky,
    );
    let mut with_median = settings(vec![complementary("c", 200.0)]);
    with_median.prefilters.accelerometer =
        crate::prefilter::PrefilterSettings::Median { faults: 1 };
    let mut engine = Engine::new(&with_median).unwrap();
    let filtered = run(&mut engine, spiky);
    let clean = run(
        &mut Engine::new(&settings(vec![complementary("c", 200.0)])).unwrap(),
        normal,
    );
    // The median delays the accelerometer by one sample, so it is compared from 0.5 s on, where
    // the roll is steady.
    let worst = |out: &[Output]| {
        out.iter()
            .zip(&clean)
            .skip(100)
            .map(|(o, c)| (o.estimate.euler.roll - c.estimate.euler.roll).abs())
            .fold(0.0, f64::max)
    };
    assert!(worst(&plain) > 1e-4, "{}", worst(&plain));
    assert!(worst(&filtered) < 1e-5, "{}", worst(&filtered));
    assert_eq!(engine.sample_counts()[Sensor::Imu.index()].filtered, 8);
    assert!(filtered
        .iter()
        .any(|o| o.status.sensor(Sensor::Imu).rejected));
}

#[test]
fn every_method_runs_side_by_side_and_finds_the_tilt() {
    use crate::{error_state, gravity_kf, lns};
    let spec = |name: &str, method| EstimatorSpec {
        name: name.into(),
        rate_hz: 50.0,
        method,
    };
    let mut engine = Engine::new(&settings(vec![
        complementary("complementary", 50.0),
        spec(
            "gravity_kf",
            Method::GravityKf(gravity_kf::GravityKfSettings::default()),
        ),
        spec("lns", Method::Lns(lns::LnsModel::default())),
        spec(
            "lns_dissertation",
            Method::Lns(lns::LnsModel::Dissertation(lns::LnsSettings::default())),
        ),
        spec(
            "error_state",
            Method::ErrorState(error_state::ErrorStateSettings::default()),
        ),
    ]))
    .unwrap();
    // At rest, rolled 0.1 rad, with the magnetometer: every method settles on the roll.
    let out = run(&mut engine, |i| {
        let t = i as f64 * 0.005;
        let mut v = vec![Sample::Imu(ImuSample {
            t_s: t,
            specific_force: Vector3::new(0.0, 9.80665 * 0.1f64.sin(), 9.80665 * 0.1f64.cos()),
            angular_rate: Vector3::zeros(),
            temperature_c: 25.0,
        })];
        if i % 4 == 0 {
            v.push(mag(t));
        }
        v
    });
    for index in 0..5 {
        let mine: Vec<_> = out.iter().filter(|o| o.estimator == index).collect();
        // (The LNS filter first averages its initialisation samples at rest, so it starts later.)
        assert!(
            mine.len() >= 70,
            "estimator {index}: {} outputs",
            mine.len()
        );
        assert!(mine.iter().all(|o| o.estimate.is_finite()));
        let last = mine.last().unwrap();
        assert!(
            (last.estimate.euler.roll - 0.1).abs() < 0.01 && last.estimate.euler.pitch.abs() < 0.01,
            "estimator {index}: {:?}",
            last.estimate.euler
        );
        assert!(!last.status.diverged_reset);
    }
    // The error-state filter estimates velocity and position; the complementary filter does not.
    assert!(out
        .iter()
        .any(|o| o.estimator == 4 && o.estimate.velocity.is_some()));
    assert!(out
        .iter()
        .all(|o| o.estimator != 0 || o.estimate.position.is_none()));
}

#[test]
fn gnss_fixes_map_onto_the_tangent_plane() {
    use super::adapters::error_state::enu_from;
    let fix = |lat_deg: f64, lon_deg: f64, h: f64| GnssSample {
        t_s: 0.0,
        latitude_rad: lat_deg.to_radians(),
        longitude_rad: lon_deg.to_radians(),
        height_m: h,
        velocity_ned_m_s: Vector3::zeros(),
        horizontal_accuracy_m: 1.0,
        vertical_accuracy_m: 1.0,
        speed_accuracy_m_s: 0.1,
        has_fix: true,
    };
    let origin = fix(50.45, 30.52, 180.0);
    // 0.001° of latitude at 50.45° N is 111.25 m; of longitude, 71.0 m (WGS-84).
    let p = enu_from(&origin, &fix(50.451, 30.521, 185.0));
    assert!((p.y - 111.25).abs() < 0.1, "{p}");
    assert!((p.x - 71.03).abs() < 0.1, "{p}");
    assert!((p.z - 5.0).abs() < 1e-9);
}

#[test]
fn ticks_skipped_after_a_stall_give_no_output_but_the_samples_are_still_taken() {
    let mut engine = Engine::new(&settings(vec![
        complementary("fast", 200.0),
        complementary("slow", 50.0),
    ]))
    .unwrap();
    let mut out = Vec::new();
    engine.start(0.0);
    for i in 0..100 {
        engine.push(imu(i as f64 * 0.005, 0.0));
    }
    // Held up for half a second: the newest tick alone is wanted.
    engine.skip_ticks_through(0.495 - 0.005);
    engine.advance_to(0.495, &mut out);
    let ticks: Vec<_> = out.iter().map(|o| (o.estimator, o.tick)).collect();
    assert_eq!(
        ticks,
        [(0, 99)],
        "only the fast estimator's tick at 0.495 s is due"
    );
    assert_eq!(engine.estimator_counts(0).unwrap().skipped_ticks, 99);
    assert_eq!(engine.estimator_counts(1).unwrap().skipped_ticks, 25);
    assert_eq!(engine.sample_counts()[Sensor::Imu.index()].accepted, 100);
    // Skipping what already ran does nothing.
    engine.skip_ticks_through(0.495);
    assert_eq!(engine.estimator_counts(0).unwrap().skipped_ticks, 99);
}

#[test]
fn a_shifted_origin_moves_the_ticks_and_keeps_their_numbers() {
    let mut engine = Engine::new(&settings(vec![complementary("fast", 200.0)])).unwrap();
    let mut out = Vec::new();
    engine.start(0.0);
    engine.push(imu(0.0, 0.0));
    engine.advance_to(0.0, &mut out);
    engine.shift_origin(0.0012);
    engine.push(imu(0.006, 0.0));
    engine.advance_to(0.0061, &mut out);
    assert_eq!(out.len(), 1, "tick 1 is at 6.2 ms now");
    engine.advance_to(0.0062, &mut out);
    assert_eq!(out.len(), 2);
    assert_eq!(out[1].tick, 1);
    assert!((out[1].estimate.t_s - 0.0062).abs() < 1e-12);
}

#[test]
fn an_imu_gap_longer_than_an_estimator_bridges_restarts_it_with_a_flag_not_a_reset() {
    let mut engine = Engine::new(&settings(vec![complementary("c", 200.0)])).unwrap();
    let mut out = Vec::new();
    engine.start(0.0);
    for i in 0..20 {
        engine.push(imu(i as f64 * 0.005, 0.2));
        engine.advance_to(i as f64 * 0.005, &mut out);
    }
    assert!(out.iter().all(|o| !o.status.restarted));
    // Silent for 2 s, far beyond the filter's 0.5 s step: started afresh from the next sample.
    let resumed = 0.095 + 2.0;
    out.clear();
    engine.skip_ticks_through(resumed - 0.005);
    engine.push(imu(resumed, 0.2));
    engine.advance_to(resumed, &mut out);
    engine.push(imu(resumed + 0.005, 0.2));
    engine.advance_to(resumed + 0.005, &mut out);
    let flags: Vec<_> = out
        .iter()
        .map(|o| (o.status.restarted, o.status.diverged_reset))
        .collect();
    assert_eq!(flags, [(true, false), (false, false)]);
    let counts = engine.estimator_counts(0).unwrap();
    assert_eq!((counts.gap_restarts, counts.resets), (1, 0));
    assert!((out[1].estimate.euler.roll - 0.2).abs() < 0.01);
}

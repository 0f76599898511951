//! Behaviour of the filter as a whole; each update's own rules are tested here too because
//! they act through the shared `correct` path.

use super::*;
use std::f64::consts::FRAC_PI_2;

const G: f64 = crate::STANDARD_GRAVITY;
/// The Earth's field at Kyiv, ENU, µT.
const FIELD_ENU: Vector3<f64> = Vector3::new(0.0, 18.964, -46.962);

fn at_rest(attitude: &UnitQuaternion<f64>) -> Vector3<f64> {
    attitude.inverse() * Vector3::new(0.0, 0.0, G)
}

fn field(attitude: &UnitQuaternion<f64>) -> Vector3<f64> {
    attitude.inverse() * FIELD_ENU
}

fn filter() -> ErrorStateEkf {
    ErrorStateEkf::new(ErrorStateSettings::default())
}

#[test]
fn alignment_takes_tilt_from_gravity_and_heading_from_the_field() {
    let truth = quaternion_from_euler(0.1, -0.2, 2.0);
    let mut f = filter();
    f.align(&at_rest(&truth), Some(&field(&truth))).unwrap();
    assert!(f.attitude().angle_to(&truth) < 1e-9);
    let s = f.status();
    assert!(s.tilt_aligned && s.heading_aligned && !s.position_aligned);
    // Tilt only: the heading is kept.
    let mut f = filter();
    f.align(&at_rest(&truth), None).unwrap();
    let e = f.euler();
    assert!((e.roll - 0.1).abs() < 1e-9 && (e.pitch + 0.2).abs() < 1e-9 && e.yaw.abs() < 1e-9);
    assert!(!f.status().heading_aligned);
    // A body that is being pushed cannot be levelled from its accelerometer.
    let before = *f.nominal();
    assert_eq!(
        f.align(&Vector3::new(4.0, 0.0, G), None),
        Err(Rejected::NotStationary)
    );
    assert_eq!(*f.nominal(), before);
}

#[test]
fn at_rest_the_state_holds_and_the_uncertainty_grows() {
    let mut f = filter();
    let level = Vector3::new(0.0, 0.0, G);
    f.align(&level, None).unwrap();
    let before = f.covariance_diagonal();
    for _ in 0..1000 {
        f.predict(0.01, &Vector3::zeros(), &level).unwrap();
    }
    assert!(f.velocity().norm() < 1e-12 && f.position().norm() < 1e-12);
    let after = f.covariance_diagonal();
    for i in 0..after.len() {
        assert!(
            after[i] >= before[i],
            "variance {i} shrank without a measurement"
        );
    }
    // The position variance grows at least by the integrated velocity variance.
    assert!(after[POSITION] > before[POSITION] + 10.0f64.powi(2) * before[VELOCITY] * 0.9);
}

#[test]
fn gnss_fixes_initialise_then_correct_position_and_velocity() {
    let mut f = filter();
    let level = Vector3::new(0.0, 0.0, G);
    f.align(&level, None).unwrap();
    let fix = Vector3::new(100.0, -50.0, 3.0);
    let update = f.update_gnss(&fix, Some(&Vector3::zeros())).unwrap();
    assert!(update.adopted);
    assert_eq!(f.position(), fix);
    // The fix-to-fix noise only: the receiver's slow error is a state, zero at the first fix.
    assert!((f.covariance()[(POSITION, POSITION)] - 0.5f64.powi(2)).abs() < 1e-12);
    for _ in 0..20 {
        f.predict(0.01, &Vector3::zeros(), &level).unwrap();
    }
    let moved = fix + Vector3::new(3.0, 0.0, 0.0);
    let variance_before = f.covariance()[(POSITION, POSITION)];
    let update = f.update_gnss(&moved, Some(&Vector3::zeros())).unwrap();
    assert!(!update.adopted && update.nis > 0.0);
    let x = f.position().x - fix.x;
    assert!(x > 0.5 && x < 2.5, "moved {x} m toward a 3 m offset");
    assert!(f.covariance()[(POSITION, POSITION)] < variance_before);
}

#[test]
fn the_magnetometer_corrects_heading_and_wraps_through_180_degrees() {
    let truth = quaternion_from_euler(0.05, 0.02, 3.1);
    let mut f = filter();
    f.align(&at_rest(&truth), Some(&field(&truth))).unwrap();
    // The body turns to −3.1 rad (through ±180°) without the filter knowing.
    let turned = quaternion_from_euler(0.05, 0.02, -3.1);
    for _ in 0..50 {
        f.update_magnetometer(&field(&turned)).unwrap();
    }
    let yaw = f.euler().yaw;
    assert!(
        crate::attitude::wrap_pi(yaw + 3.1).abs() < 0.01,
        "yaw {yaw}"
    );
}

#[test]
fn a_vertical_field_or_a_body_on_its_nose_gives_no_heading() {
    let mut f = filter();
    let level = Vector3::new(0.0, 0.0, G);
    f.align(&level, None).unwrap();
    assert!(matches!(
        f.update_magnetometer(&Vector3::new(0.0, 0.0, -50.0)),
        Err(Rejected::HeadingUndefined { .. })
    ));
    let nose_down = quaternion_from_euler(0.0, FRAC_PI_2 - 0.01, 0.0);
    f.align(&at_rest(&nose_down), None).unwrap();
    assert!(matches!(
        f.update_magnetometer(&field(&nose_down)),
        Err(Rejected::HeadingUndefined { .. })
    ));
}

#[test]
fn zero_velocity_updates_need_rest_and_stop_a_drift() {
    let mut f = filter();
    let level = Vector3::new(0.0, 0.0, G);
    f.align(&level, None).unwrap();
    assert_eq!(f.update_zero_velocity(), Err(Rejected::NotStationary));
    // An uncorrected 0.05 m/s² accelerometer bias makes the velocity drift.
    let biased = level + Vector3::new(0.05, 0.0, 0.0);
    for _ in 0..100 {
        f.predict(0.01, &Vector3::zeros(), &biased).unwrap();
    }
    assert!(f.is_stationary());
    assert!(f.velocity().x > 0.04);
    for _ in 0..500 {
        f.predict(0.01, &Vector3::zeros(), &biased).unwrap();
        f.update_zero_velocity().unwrap();
    }
    assert!(f.velocity().norm() < 1e-3, "{}", f.velocity());
    // A sudden turn ends the rest at once.
    f.predict(0.01, &Vector3::new(0.0, 0.0, 0.5), &biased)
        .unwrap();
    assert_eq!(f.update_zero_velocity(), Err(Rejected::NotStationary));
}

#[test]
fn gravity_updates_level_a_misaligned_filter() {
    let truth = quaternion_from_euler(0.03, -0.02, 0.0);
    let mut f = filter();
    f.align(&Vector3::new(0.0, 0.0, G), None).unwrap(); // thinks it is level
    let accel = at_rest(&truth);
    for _ in 0..300 {
        f.predict(0.01, &Vector3::zeros(), &accel).unwrap();
        if f.is_stationary() {
            f.update_gravity().unwrap();
        }
    }
    let e = f.euler();
    // Tilt and a horizontal accelerometer bias are indistinguishable at rest; the prior (2°
    // tilt against 0.05 m/s² bias) puts almost all of it into the tilt.
    assert!(
        (e.roll - 0.03).abs() < 0.002 && (e.pitch + 0.02).abs() < 0.002,
        "{e:?}"
    );
}

#[test]
fn gyro_bias_is_learnt_from_gravity_and_the_magnetometer_when_the_gyro_turns_the_attitude() {
    // What a bias does while the gyro turns the attitude (in motion): here at rest with the hold
    // off, so that the attitude drifts with the bias and gravity and the field see the drift.
    let bias = Vector3::new(0.4, -0.3, 0.35).map(f64::to_radians);
    let truth = quaternion_from_euler(0.0, 0.0, 1.0);
    let mut f = ErrorStateEkf::new(ErrorStateSettings {
        hold_attitude_at_rest: false,
        ..Default::default()
    });
    f.align(&at_rest(&truth), Some(&field(&truth))).unwrap();
    for k in 0..6000 {
        f.predict(0.01, &bias, &at_rest(&truth)).unwrap();
        f.update_zero_velocity().ok();
        f.update_gravity().ok();
        if k % 10 == 0 {
            f.update_magnetometer(&field(&truth)).unwrap();
        }
    }
    let error = (f.gyro_bias() - bias).map(f64::to_degrees);
    assert!(error.amax() < 0.02, "bias error {error} °/s");
    assert!(f.attitude().angle_to(&truth).to_degrees() < 0.1);
}

#[test]
fn a_runaway_speed_is_answered_with_a_reset() {
    let mut f = filter();
    let push = Vector3::new(150.0, 0.0, G);
    f.align(&Vector3::new(0.0, 0.0, G), None).unwrap();
    let mut steps = 0;
    while f.status().resets == 0 && steps < 1000 {
        f.predict(0.1, &Vector3::zeros(), &push).unwrap();
        steps += 1;
    }
    let status = f.status();
    assert_eq!(status.resets, 1);
    assert!(matches!(status.last_reset, Some(ResetCause::Speed { .. })));
    assert!(f.velocity().norm() <= f.settings().divergence.max_speed_m_s);
    assert_eq!(
        f.covariance(),
        &covariance::initial_covariance(&f.settings().initial_sigma)
    );
}

#[test]
fn the_covariance_diagonal_reports_euler_angle_variances() {
    let mut f = filter();
    // Rolled 90°: a local error about the body's z axis is then a pitch error, not a yaw one.
    let rolled = quaternion_from_euler(FRAC_PI_2, 0.0, 0.0);
    f.align(&at_rest(&rolled), None).unwrap();
    let p = f.covariance();
    let d = f.covariance_diagonal();
    assert!((d[0] - p[(0, 0)]).abs() < 1e-12);
    assert!((d[1] - p[(2, 2)]).abs() < 1e-9, "{} vs {}", d[1], p[(2, 2)]);
    assert!((d[2] - p[(1, 1)]).abs() < 1e-9);
    assert_eq!(d[VELOCITY..], p.diagonal().as_slice()[VELOCITY..d.len()]);
}

#[test]
fn gate_thresholds_are_the_chi_square_quantiles() {
    assert_eq!(GateProbability::P999.threshold(1), 10.828);
    assert_eq!(GateProbability::P999.threshold(6), 22.458);
    assert_eq!(GateProbability::P99.threshold(3), 11.345);
    assert!(GateProbability::Off.threshold(3).is_infinite());
}

#[test]
fn a_smooth_cruise_that_looks_like_rest_is_gated_not_reset() {
    // Driving straight at 2 m/s with no vibration: the IMU reads exactly what it reads at rest.
    let mut f = filter();
    let level = Vector3::new(0.0, 0.0, G);
    f.align(&level, None).unwrap();
    f.update_gnss(&Vector3::zeros(), Some(&Vector3::new(2.0, 0.0, 0.0)))
        .unwrap();
    let mut gated = 0;
    for k in 1..=300 {
        f.predict(0.01, &Vector3::zeros(), &level).unwrap();
        if k % 20 == 0 {
            let x = 2.0 * k as f64 * 0.01;
            f.update_gnss(
                &Vector3::new(x, 0.0, 0.0),
                Some(&Vector3::new(2.0, 0.0, 0.0)),
            )
            .unwrap();
        }
        if f.is_stationary() {
            match f.update_zero_velocity() {
                Err(Rejected::Gated { .. }) => gated += 1,
                other => panic!("a 2 m/s cruise passed as rest: {other:?}"),
            }
        }
    }
    assert!(gated > 200);
    assert_eq!(f.status().resets, 0);
    assert!((f.velocity().x - 2.0).abs() < 0.1, "{}", f.velocity());
}

#[test]
fn a_heading_update_turns_about_the_vertical_and_never_tilts() {
    // Rolled 60°: a heading error is then mostly about body y and z, and with the tilt known
    // far better than the heading (2° against 10°) an unrestricted gain would pitch the body.
    let truth = quaternion_from_euler(FRAC_PI_2 * 2.0 / 3.0, 0.2, 1.0);
    let mut f = filter();
    f.align(&at_rest(&truth), Some(&field(&truth))).unwrap();
    let before = f.euler();
    let ba = f.accel_bias();
    let turned = quaternion_from_euler(FRAC_PI_2 * 2.0 / 3.0, 0.2, 1.1);
    let update = f.update_magnetometer(&field(&turned)).unwrap();
    assert!(!update.adopted && update.nis > 0.0);
    let after = f.euler();
    assert!(after.yaw - before.yaw > 0.05, "{before:?} -> {after:?}");
    assert!(
        (after.roll - before.roll).abs() < 1e-9 && (after.pitch - before.pitch).abs() < 1e-9,
        "{before:?} -> {after:?}"
    );
    assert_eq!(f.accel_bias(), ba);
}

#[test]
fn accelerometer_bias_is_learnt_from_rests_at_two_headings() {
    // At one attitude a horizontal bias is indistinguishable from tilt; turning 180° about the
    // vertical reverses the tilt it mimics, which separates the two.
    // An uncalibrated accelerometer's bias, and a prior that admits it (the default is the seed
    // calibration's 0.005 m/s², a sixteenth of this).
    let bias = Vector3::new(0.08, -0.06, 0.04);
    let mut attitude = quaternion_from_euler(0.02, -0.01, 0.3);
    let mut settings = ErrorStateSettings::default();
    settings.initial_sigma.accel_bias_m_s2 = 0.05;
    let mut f = ErrorStateEkf::new(settings);
    f.align(&(at_rest(&attitude) + bias), Some(&field(&attitude)))
        .unwrap();
    let rate = Vector3::new(0.0, 0.0, 0.5);
    let step = |f: &mut ErrorStateEkf, attitude: &UnitQuaternion<f64>, w: &Vector3<f64>| {
        f.predict(0.01, w, &(at_rest(attitude) + bias)).unwrap();
        f.update_zero_velocity().ok();
        // As the engine does: at rest the zero-rate update learns the gyro bias (the attitude is
        // held, so nothing else sees it), which the turn's tilt then depends on.
        f.update_zero_rate().ok();
        f.update_gravity().ok();
        f.update_magnetometer(&field(attitude)).ok();
    };
    for _ in 0..3000 {
        step(&mut f, &attitude, &Vector3::zeros());
    }
    let turn_steps = (std::f64::consts::PI / 0.5 / 0.01).round() as usize;
    for _ in 0..turn_steps {
        step(&mut f, &attitude, &rate);
        // The body turns about its own z, which is the vertical to within 1.3°.
        attitude *= UnitQuaternion::from_scaled_axis(rate * 0.01);
    }
    for _ in 0..3000 {
        step(&mut f, &attitude, &Vector3::zeros());
    }
    let error = f.accel_bias() - bias;
    assert!(
        error.amax() < 0.02,
        "bias {} against {bias}",
        f.accel_bias()
    );
    // And the tilt is the true one, not the bias-mimicking one (0.08 m/s² is 0.47°).
    let (roll, pitch, _) = attitude.euler_angles();
    let e = f.euler();
    assert!(
        (e.roll - roll).abs().to_degrees() < 0.05 && (e.pitch - pitch).abs().to_degrees() < 0.05,
        "{e:?} against roll {roll} pitch {pitch}"
    );
}

#[test]
fn at_rest_the_attitude_is_held_and_the_zero_rate_update_learns_the_gyro_bias() {
    // No magnetometer: nothing observes the heading, which a gyro integrating its bias and
    // noise would walk (0.35 °/s for a minute: 21°).
    let bias = Vector3::new(0.4, -0.3, 0.35).map(f64::to_radians);
    let truth = quaternion_from_euler(0.02, -0.01, 1.0);
    let mut f = filter();
    f.align(&at_rest(&truth), None).unwrap();
    let yaw = f.euler().yaw;
    for _ in 0..6000 {
        f.predict(0.01, &bias, &at_rest(&truth)).unwrap();
        f.update_zero_velocity().ok();
        f.update_zero_rate().ok();
        f.update_gravity().ok();
    }
    assert!(f.is_stationary());
    let error = (f.gyro_bias() - bias).map(f64::to_degrees);
    assert!(error.amax() < 0.01, "bias error {error} °/s");
    // Held from the detector's first stationary sample on (0.25 s of the bias: 0.09°).
    assert!(
        (f.euler().yaw - yaw).abs().to_degrees() < 0.1,
        "{:?}",
        f.euler()
    );
    // The hold does not grow the attitude's variance.
    let p = f.covariance();
    assert!(p[(2, 2)].sqrt().to_degrees() < 10.0 + 1e-9);
    // With the hold off, the same minute walks the heading by the bias the filter is still
    // learning: what the hold removes.
    let mut g = ErrorStateEkf::new(ErrorStateSettings {
        hold_attitude_at_rest: false,
        ..Default::default()
    });
    g.align(&at_rest(&truth), None).unwrap();
    for _ in 0..6000 {
        g.predict(0.01, &bias, &at_rest(&truth)).unwrap();
        g.update_zero_velocity().ok();
        g.update_zero_rate().ok();
        g.update_gravity().ok();
    }
    assert!((g.euler().yaw - yaw).abs() > (f.euler().yaw - yaw).abs());
}

//! Property tests of the error-state filter: under random and adversarial input (NaN, ±∞,
//! huge values, bad time steps, outlier fixes, fields in any direction) the state and the
//! covariance stay finite, the covariance stays symmetric positive semi-definite, the state
//! stays within the divergence limits (speed, biases; the filter resets itself to keep them),
//! and a refused input leaves the state exactly as it was.

use nalgebra::Vector3;
use proptest::prelude::*;
use shmfusion_estimators::error_state::{ErrorCovariance, ErrorStateEkf, ErrorStateSettings};

/// A number that is usually plausible for a sensor, sometimes extreme, sometimes not a number.
fn number(typical: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -typical..typical,
        1 => prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(1e300),
            Just(-1e300),
            Just(f64::MIN_POSITIVE),
            any::<f64>(),
        ],
    ]
}

fn vector(typical: f64) -> impl Strategy<Value = Vector3<f64>> {
    (number(typical), number(typical), number(typical)).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A specific force near gravity (so that rest and gravity updates happen) or anything.
fn specific_force() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![
        3 => (-0.3..0.3f64, -0.3..0.3f64, 9.5..10.1f64).prop_map(|(x, y, z)| Vector3::new(x, y, z)),
        2 => vector(200.0),
    ]
}

fn angular_rate() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![
        3 => (-0.01..0.01f64, -0.01..0.01f64, -0.01..0.01f64).prop_map(|(x, y, z)| Vector3::new(x, y, z)),
        2 => vector(40.0),
    ]
}

#[derive(Debug, Clone)]
enum Op {
    Align(Vector3<f64>, Option<Vector3<f64>>),
    Predict(f64, Vector3<f64>, Vector3<f64>),
    /// The same IMU sample many times: a stuck sensor, or a sustained push that runs away.
    Repeat(u16, f64, Vector3<f64>, Vector3<f64>),
    Gnss(Vector3<f64>, Option<Vector3<f64>>),
    Magnetometer(Vector3<f64>),
    ZeroVelocity,
    Gravity,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => (specific_force(), proptest::option::of(vector(60.0))).prop_map(|(a, m)| Op::Align(a, m)),
        12 => (
            prop_oneof![4 => 0.001..0.02f64, 1 => number(1.0)],
            angular_rate(),
            specific_force()
        )
            .prop_map(|(dt, w, f)| Op::Predict(dt, w, f)),
        1 => (1..1000u16, 0.001..0.1f64, angular_rate(), specific_force())
            .prop_map(|(n, dt, w, f)| Op::Repeat(n, dt, w, f)),
        2 => (vector(2e4), proptest::option::of(vector(30.0))).prop_map(|(p, v)| Op::Gnss(p, v)),
        2 => vector(60.0).prop_map(Op::Magnetometer),
        2 => Just(Op::ZeroVelocity),
        2 => Just(Op::Gravity),
    ]
}

fn apply(filter: &mut ErrorStateEkf, op: &Op) -> bool {
    match op {
        Op::Align(a, m) => filter.align(a, m.as_ref()).is_ok(),
        Op::Predict(dt, w, f) => filter.predict(*dt, w, f).is_ok(),
        Op::Repeat(n, dt, w, f) => (0..*n).all(|_| filter.predict(*dt, w, f).is_ok()),
        Op::Gnss(p, v) => filter.update_gnss(p, v.as_ref()).is_ok(),
        Op::Magnetometer(m) => filter.update_magnetometer(m).is_ok(),
        Op::ZeroVelocity => filter.update_zero_velocity().is_ok(),
        Op::Gravity => filter.update_gravity().is_ok(),
    }
}

/// The covariance is finite, exactly symmetric and positive semi-definite (smallest eigenvalue
/// not below −1e-9 of the largest, the rounding of an eigen-decomposition).
fn check_covariance(p: &ErrorCovariance) -> Result<(), TestCaseError> {
    prop_assert!(p.iter().all(|v| v.is_finite()), "non-finite covariance");
    prop_assert!(*p == p.transpose(), "asymmetric covariance");
    let eigenvalues = p.symmetric_eigenvalues();
    let largest = eigenvalues.max().max(1e-300);
    prop_assert!(
        eigenvalues.min() >= -1e-9 * largest,
        "eigenvalues {:?}",
        eigenvalues.as_slice()
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn state_and_covariance_stay_finite_symmetric_and_positive(
        ops in proptest::collection::vec(op(), 1..300)
    ) {
        let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
        for op in &ops {
            let before_state = *filter.nominal();
            let before_covariance = *filter.covariance();
            let accepted = apply(&mut filter, op);
            prop_assert!(filter.nominal().is_finite(), "non-finite state after {op:?}");
            check_covariance(filter.covariance())?;
            if !accepted {
                prop_assert_eq!(*filter.nominal(), before_state, "refused {:?} changed the state", op);
                prop_assert!(*filter.covariance() == before_covariance, "refused {op:?} changed the covariance");
            }
            let limits = filter.settings().divergence;
            let state = filter.nominal();
            prop_assert!(state.velocity.norm() <= limits.max_speed_m_s, "speed after {op:?}");
            prop_assert!(state.gyro_bias.amax() <= limits.max_gyro_bias_rad_s);
            prop_assert!(state.accel_bias.amax() <= limits.max_accel_bias_m_s2);
            let d = filter.covariance_diagonal();
            prop_assert!(d.iter().all(|v| v.is_finite() && *v >= 0.0), "diagonal {d:?}");
        }
    }
}

/// A GNSS receiver that jumps 5 km away and stays there: the first fixes are gated, then the
/// filter takes itself to be wrong, resets to the fix, counts the reset and goes on.
#[test]
fn a_persistent_jump_is_gated_then_answered_with_a_reset() {
    let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
    let level = Vector3::new(0.0, 0.0, 9.80665);
    filter.align(&level, None).unwrap();
    filter
        .update_gnss(&Vector3::zeros(), Some(&Vector3::zeros()))
        .unwrap();
    let far = Vector3::new(5000.0, 0.0, 0.0);
    let limit = filter.settings().divergence.max_consecutive_gated;
    for i in 1..=limit {
        for _ in 0..20 {
            filter.predict(0.01, &Vector3::zeros(), &level).unwrap();
        }
        let result = filter.update_gnss(&far, Some(&Vector3::zeros()));
        if i < limit {
            assert!(result.is_err(), "fix {i} should be gated");
            assert_eq!(filter.status().resets, 0);
        } else {
            assert!(result.unwrap().adopted);
        }
    }
    let status = filter.status();
    assert_eq!(status.resets, 1);
    assert_eq!(status.gated_updates, u64::from(limit));
    assert!((filter.position() - far).norm() < 1e-9);
}

/// Non-finite and out-of-range input is refused, counted, and changes nothing.
#[test]
fn bad_input_is_refused_with_the_state_unchanged() {
    let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
    let level = Vector3::new(0.0, 0.0, 9.80665);
    filter.predict(0.01, &Vector3::zeros(), &level).unwrap();
    let before = *filter.nominal();
    let bad = [
        filter.predict(f64::NAN, &Vector3::zeros(), &level).is_err(),
        filter.predict(-0.01, &Vector3::zeros(), &level).is_err(),
        filter.predict(10.0, &Vector3::zeros(), &level).is_err(),
        filter
            .predict(0.01, &Vector3::new(f64::INFINITY, 0.0, 0.0), &level)
            .is_err(),
        filter
            .predict(0.01, &Vector3::zeros(), &Vector3::new(0.0, 0.0, 1e9))
            .is_err(),
        filter
            .update_gnss(&Vector3::new(f64::NAN, 0.0, 0.0), None)
            .is_err(),
        filter
            .update_gnss(&Vector3::zeros(), Some(&Vector3::new(1e4, 0.0, 0.0)))
            .is_err(),
        filter
            .update_magnetometer(&Vector3::new(0.0, 0.0, 0.0))
            .is_err(),
        filter
            .update_magnetometer(&Vector3::new(0.0, 1e5, 0.0))
            .is_err(),
    ];
    assert!(bad.iter().all(|&refused| refused));
    assert_eq!(*filter.nominal(), before);
    assert_eq!(filter.status().rejected_inputs, bad.len() as u64);
    let message = filter
        .predict(0.01, &Vector3::new(0.0, f64::NAN, 0.0), &level)
        .unwrap_err()
        .to_string();
    assert_eq!(message, "angular rate is not finite");
}

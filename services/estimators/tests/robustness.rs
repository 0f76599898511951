//! Property tests: under random and adversarial input (NaN, infinities, huge values, bad time
//! steps, upside-down and spinning sensors) every filter's state and covariance stay finite and
//! the covariance stays symmetric positive semi-definite; the pre-filters never emit a
//! non-finite value.

use nalgebra::{SMatrix, Vector3};
use proptest::prelude::*;

use shmfusion_estimators::gravity_kf::{GravityKf, GravityKfSettings};
use shmfusion_estimators::lns::model::Kinematics;
use shmfusion_estimators::lns::{LnsFilter, LnsSettings};
use shmfusion_estimators::prefilter::{
    DiagnosticSettings, Extrapolation, Prefilter, PrefilterSettings,
};

/// A number that is usually plausible and sometimes hostile.
fn number(scale: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -scale..scale,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e-300), Just(0.0)],
    ]
}

fn vector(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    (number(scale), number(scale), number(scale)).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A time step: usually 0.005–0.05 s, sometimes zero, negative, huge or not a number.
fn step() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 0.005..0.05f64,
        1 => prop_oneof![Just(0.0), Just(-0.01), Just(10.0), Just(f64::NAN), Just(1e-9)],
    ]
}

/// Specific force near gravity in any direction (including upside down and in free fall), or
/// hostile.
fn specific_force() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![
        3 => (-1.0..1.0f64, -1.0..1.0f64, 0.5..1.5f64).prop_map(|(x, y, z)| Vector3::new(x, y, 9.8 * z)),
        1 => vector(200.0),
    ]
}

fn assert_healthy<const N: usize>(x: &[f64], p: &SMatrix<f64, N, N>) -> Result<(), TestCaseError> {
    prop_assert!(x.iter().all(|v| v.is_finite()), "state not finite: {x:?}");
    prop_assert!(p.iter().all(|v| v.is_finite()), "covariance not finite");
    let asymmetry = (p - p.transpose()).abs().max();
    prop_assert!(
        asymmetry <= 1e-12 * p.abs().max().max(1.0),
        "asymmetric by {asymmetry}"
    );
    // Dynamic size: the eigen-decomposition of a const-generic matrix needs bounds N can't state.
    let smallest = nalgebra::DMatrix::from_column_slice(N, N, p.as_slice())
        .symmetric_eigenvalues()
        .min();
    prop_assert!(
        smallest >= -1e-9 * p.trace().abs().max(1.0),
        "eigenvalue {smallest}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn lns_stays_finite_and_psd(
        seed_kinematics in any::<bool>(),
        steps in prop::collection::vec((step(), specific_force(), vector(5.0)), 1..150),
    ) {
        let kinematics = if seed_kinematics { Kinematics::Seed } else { Kinematics::Exact };
        let mut lns = LnsFilter::new(LnsSettings { kinematics, initial_samples: 2, ..Default::default() });
        for (dt, f, w) in steps {
            let refused_input = !f.iter().chain(w.iter()).all(|v| v.is_finite());
            let _ = lns.predict(dt);
            let predicted = (*lns.state(), *lns.covariance());
            if lns.update_imu(&f, &w).is_err() && refused_input {
                // Refused input leaves the filter as the prediction left it.
                prop_assert_eq!((*lns.state(), *lns.covariance()), predicted);
            }
            assert_healthy(lns.state().as_slice(), lns.covariance())?;
            let o = lns.odometry();
            prop_assert!(o.speed_m_s.is_finite() && o.distance_m.is_finite());
        }
    }

    #[test]
    fn gravity_kf_stays_finite_and_psd(
        steps in prop::collection::vec((step(), specific_force(), vector(40.0)), 1..300),
    ) {
        let mut kf = GravityKf::new(GravityKfSettings::default());
        for (dt, f, w) in steps {
            let _ = kf.predict(dt, &w);
            let _ = kf.update_accel(&f);
            assert_healthy(kf.state().as_slice(), kf.covariance())?;
            if let Some((roll, pitch, yaw)) = kf.euler() {
                prop_assert!(roll.is_finite() && pitch.is_finite() && yaw.is_finite());
            }
        }
    }

    #[test]
    fn prefilters_never_emit_non_finite_values(
        kind in 0..5usize,
        samples in prop::collection::vec(number(1e3), 1..200),
    ) {
        let settings = match kind {
            0 => PrefilterSettings::None,
            1 => PrefilterSettings::Median { faults: 2 },
            2 => PrefilterSettings::Diagnostic(DiagnosticSettings::default()),
            3 => PrefilterSettings::Diagnostic(DiagnosticSettings {
                threshold: 5.0,
                extrapolation: Extrapolation::FirstOrder,
                reacquire_after: Some(3),
            }),
            _ => PrefilterSettings::ClosestPair,
        };
        let mut filter = Prefilter::new(settings);
        let mut refused = 0u64;
        for x in samples {
            match filter.filter(x) {
                Ok(y) => prop_assert!(y.is_finite(), "{x} → {y}"),
                Err(_) => {
                    prop_assert!(!x.is_finite());
                    refused += 1;
                }
            }
        }
        prop_assert!(filter.rejected() >= refused);
    }
}

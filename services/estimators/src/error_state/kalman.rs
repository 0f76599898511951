//! One Kalman measurement update of the error state, shared by every aiding sensor: innovation
//! covariance, chi-square gate on the normalised innovation squared (NIS), gain, and the
//! Joseph-form covariance update.

use nalgebra::{Cholesky, SMatrix, SVector, Vector3};

use super::covariance::{ErrorCovariance, ErrorVector, ATTITUDE, GYRO_BIAS, N};

/// A linearised measurement: `residual = z − h(x̂) ≈ H·δx + noise`, noise covariance `noise`.
pub struct Measurement<const M: usize> {
    pub jacobian: SMatrix<f64, M, N>,
    pub residual: SVector<f64, M>,
    pub noise: SMatrix<f64, M, M>,
    /// Restrictions on the correction (see [`Gain`]).
    pub gain: Gain,
}

/// Which states a measurement may correct. The Joseph form keeps the covariance right for any
/// gain, so restricting the optimal one is safe: each restriction replaces rows of K by their
/// best value under the restriction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain {
    /// When given (a unit body-frame axis), the attitude correction is restricted to rotations
    /// about it: a heading measurement then turns the body about the vertical and cannot tilt it
    /// through the correlations of an anisotropic covariance. Rows `K_θ` become `u·uᵀ·K_θ`.
    pub attitude_about: Option<Vector3<f64>>,
    /// 3-state blocks (by first index) left uncorrected, their rows of K zero: states that the
    /// measurement's noise model is too crude to learn (an accelerometer bias from a specific
    /// force that includes the body's own acceleration, or from a distorted heading).
    pub frozen: &'static [usize],
    /// When given (a unit body-frame axis, the vertical), the correction may neither turn the
    /// body about it nor change the gyro bias along it: rows `K_θ` and `K_bg` become
    /// `(I − u·uᵀ)·K`. A measurement that may not move the heading (zero velocity, gravity, the
    /// non-holonomic constraint, the wheels' speed) would otherwise move it through the
    /// correlations that turns and accelerations build, which is a jump, not information, while
    /// nothing observes the heading.
    ///
    /// The measurement is then also linearised about the filter's heading as if it were right:
    /// the attitude columns become `H_θ·(I − u·uᵀ)`, so the heading's (large, unobserved)
    /// variance is not in `S`. Otherwise a body velocity across the wheels of 0.3 m/s at 4 m/s
    /// (σ 0.02 m/s) looked explained by a 4° heading error (σ 10°), passed the gate with a NIS
    /// below 1, and, the heading rows being removed, was hardly corrected at all: the velocity
    /// did not follow the wheels, and the position drifted along the track by metres.
    pub level_only: Option<Vector3<f64>>,
    /// When given (a unit body-frame axis, the vertical), for the measurements of the gyro bias
    /// (zero rate at rest, the wheels' yaw rate) while nothing observes the heading: the
    /// attitude's only correction is the heading error that the vertical bias error
    /// integrated, `P_hb/P_bb` times the bias's correction (h the heading error about `u`,
    /// b the bias error along it); rows `K_θ` become `u·(P_hb/P_bb)·uᵀ·K_bg`. After the
    /// first rest's estimate (5 s on the simulator's drives, σ ≈ 1e-4 rad/s) the bias is off
    /// by as much, and the drive until the next rest carried that into the heading: that part
    /// is information. The optimal gain would also turn the heading through its correlations
    /// with the tilt and the horizontal biases (which a 10° heading variance and the gyro's
    /// noise build at rest): by tenths of a degree per second of rest, which is not.
    pub heading_by_bias: Option<Vector3<f64>>,
}

impl Gain {
    /// The optimal (Kalman) gain.
    pub const OPTIMAL: Gain = Gain {
        attitude_about: None,
        frozen: &[],
        level_only: None,
        heading_by_bias: None,
    };
}

/// The outcome of an accepted update.
pub struct Correction {
    /// The estimated error, to be injected into the nominal state.
    pub error: ErrorVector,
    /// The updated covariance (before the injection reset).
    pub covariance: ErrorCovariance,
    /// Normalised innovation squared, `yᵀS⁻¹y`.
    pub nis: f64,
}

/// Why an update was not applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateFault {
    /// `S = H·P·Hᵀ + R` has no Cholesky factor.
    InnovationNotPositiveDefinite,
    /// The NIS exceeds the gate (or is not a number).
    Gated { nis: f64, threshold: f64 },
}

/// The update of `p` by `measurement`, refused when its NIS exceeds `gate`.
///
/// The covariance uses the Joseph form `(I − KH)·P·(I − KH)ᵀ + K·R·Kᵀ`, which stays symmetric
/// positive semi-definite under rounding and for any gain, where the short form `(I − KH)·P`
/// can lose both. Because it holds for any gain, the gain may be restricted ([`Gain`]).
pub fn update<const M: usize>(
    p: &ErrorCovariance,
    measurement: &Measurement<M>,
    gate: f64,
) -> Result<Correction, UpdateFault> {
    let mut h = measurement.jacobian;
    if let Some(axis) = measurement.gain.level_only {
        let across = nalgebra::Matrix3::identity() - axis * axis.transpose();
        let columns = h.fixed_columns::<3>(ATTITUDE) * across;
        h.fixed_columns_mut::<3>(ATTITUDE).copy_from(&columns);
    }
    let h = &h;
    let noise = &measurement.noise;
    let p_ht = p * h.transpose();
    let h_p_ht = h * p_ht;
    let s = h_p_ht + noise;
    let s = (s + s.transpose()) * 0.5;
    let chol = Cholesky::new(s).ok_or(UpdateFault::InnovationNotPositiveDefinite)?;
    let nis = measurement.residual.dot(&chol.solve(&measurement.residual));
    if nis.is_nan() || nis > gate {
        return Err(UpdateFault::Gated {
            nis,
            threshold: gate,
        });
    }
    let mut gain = p_ht * chol.inverse();
    if let Some(axis) = measurement.gain.attitude_about {
        let along = axis * (axis.transpose() * gain.fixed_rows::<3>(ATTITUDE));
        gain.fixed_rows_mut::<3>(ATTITUDE).copy_from(&along);
    }
    if let Some(axis) = measurement.gain.level_only {
        let across = nalgebra::Matrix3::identity() - axis * axis.transpose();
        for block in [ATTITUDE, GYRO_BIAS] {
            let rows = across * gain.fixed_rows::<3>(block);
            gain.fixed_rows_mut::<3>(block).copy_from(&rows);
        }
    }
    if let Some(axis) = measurement.gain.heading_by_bias {
        let p_hb = (axis.transpose() * p.fixed_view::<3, 3>(ATTITUDE, GYRO_BIAS) * axis)[0];
        let p_bb = (axis.transpose() * p.fixed_view::<3, 3>(GYRO_BIAS, GYRO_BIAS) * axis)[0];
        let k_b = axis.transpose() * gain.fixed_rows::<3>(GYRO_BIAS);
        let ratio = if p_bb > 0.0 { p_hb / p_bb } else { 0.0 };
        gain.fixed_rows_mut::<3>(ATTITUDE)
            .copy_from(&(axis * k_b * ratio));
    }
    for &block in measurement.gain.frozen {
        gain.fixed_rows_mut::<3>(block).fill(0.0);
    }
    // (I − KH)·P·(I − KH)ᵀ + K·R·Kᵀ, evaluated without forming the 15×15 matrix I − KH:
    // with X = (I − KH)·P = P − K·(P·Hᵀ)ᵀ and X·Hᵀ = P·Hᵀ − K·(H·P·Hᵀ), it is
    // X − (X·Hᵀ − K·R)·Kᵀ. Three 15×15×M products instead of two 15×15×15 ones.
    let x = p - gain * p_ht.transpose();
    let x_ht = p_ht - gain * h_p_ht;
    let covariance = x - (x_ht - gain * noise) * gain.transpose();
    Ok(Correction {
        error: gain * measurement.residual,
        covariance,
        nis,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, RowSVector, Vector1};

    fn scalar_measurement(index: usize, residual: f64, variance: f64) -> Measurement<1> {
        let mut jacobian = RowSVector::<f64, N>::zeros();
        jacobian[index] = 1.0;
        Measurement {
            jacobian,
            residual: Vector1::new(residual),
            noise: Matrix1::new(variance),
            gain: Gain::OPTIMAL,
        }
    }

    #[test]
    fn a_scalar_update_matches_the_textbook_formulas() {
        let mut p = ErrorCovariance::identity() * 4.0;
        p[(6, 7)] = 1.0;
        p[(7, 6)] = 1.0;
        let c = update(&p, &scalar_measurement(6, 2.0, 1.0), 100.0).unwrap();
        // K = P h / (P66 + R) = 4/5 on state 6, 1/5 on its correlated neighbour 7.
        assert!((c.error[6] - 1.6).abs() < 1e-12);
        assert!((c.error[7] - 0.4).abs() < 1e-12);
        assert!((c.covariance[(6, 6)] - 0.8).abs() < 1e-12);
        assert!((c.covariance[(7, 7)] - (4.0 - 1.0 / 5.0)).abs() < 1e-12);
        assert!((c.nis - 0.8).abs() < 1e-12);
        assert_eq!(c.covariance[(0, 0)], 4.0);
    }

    #[test]
    fn the_covariance_is_the_joseph_form_for_a_vector_measurement() {
        let a = ErrorCovariance::from_fn(|i, j| ((i * 5 + j * 3) % 7) as f64 * 0.2 - 0.6);
        let p = a * a.transpose() + ErrorCovariance::identity();
        let mut jacobian = SMatrix::<f64, 3, N>::zeros();
        jacobian[(0, 1)] = 1.0;
        jacobian[(1, 4)] = 2.0;
        jacobian[(1, 13)] = 0.5;
        jacobian[(2, 8)] = -1.0;
        let noise = SMatrix::<f64, 3, 3>::new(2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 0.5);
        let m = Measurement {
            jacobian,
            residual: SVector::<f64, 3>::new(0.1, -0.2, 0.3),
            noise,
            gain: Gain::OPTIMAL,
        };
        let c = update(&p, &m, f64::INFINITY).unwrap();
        let s = jacobian * p * jacobian.transpose() + noise;
        let k = p * jacobian.transpose() * s.try_inverse().unwrap();
        let i_kh = ErrorCovariance::identity() - k * jacobian;
        let joseph = i_kh * p * i_kh.transpose() + k * noise * k.transpose();
        assert!((c.covariance - joseph).abs().max() < 1e-12);
        assert!((c.error - k * m.residual).abs().max() < 1e-12);
    }

    #[test]
    fn outliers_and_nan_innovations_are_gated() {
        let p = ErrorCovariance::identity();
        match update(&p, &scalar_measurement(3, 10.0, 1.0), 10.83) {
            Err(UpdateFault::Gated { nis, threshold }) => {
                assert!((nis - 50.0).abs() < 1e-9 && threshold == 10.83)
            }
            _ => panic!("a 7-sigma residual passed the gate"),
        }
        assert!(matches!(
            update(&p, &scalar_measurement(3, f64::NAN, 1.0), 10.83),
            Err(UpdateFault::Gated { .. })
        ));
        assert!(matches!(
            update(
                &ErrorCovariance::zeros(),
                &scalar_measurement(3, 0.0, 0.0),
                10.83
            ),
            Err(UpdateFault::InnovationNotPositiveDefinite)
        ));
    }
}

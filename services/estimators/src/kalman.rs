//! The Kalman-filter pieces every filter of this crate shares: the standard-gain measurement
//! update in Joseph form with an innovation gate, the covariance prediction, symmetrisation and
//! the covariance health check that divergence detection rests on.
//!
//! Written here rather than taken from a crate because the filters need fixed-size nalgebra
//! matrices, a gate that leaves the state untouched on refusal, and a prediction that uses the
//! sparsity of the transition matrix; no maintained Rust Kalman crate offers all three.

use nalgebra::{SMatrix, SVector};

use crate::rejected::Rejected;

/// χ² quantiles at 99.9 % for 1, 2, 3 and 6 degrees of freedom: default innovation gates.
pub const CHI2_999: [f64; 7] = [0.0, 10.828, 13.816, 16.266, 18.467, 20.515, 22.458];

/// `(P + Pᵀ)/2`, removing the asymmetry rounding leaves.
pub fn symmetrise<const N: usize>(p: &mut SMatrix<f64, N, N>) {
    for i in 0..N {
        for j in 0..i {
            let mean = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = mean;
            p[(j, i)] = mean;
        }
    }
}

/// Whether a covariance is usable: finite, with diagonal entries in [0, `max_variance`].
pub fn covariance_healthy<const N: usize>(p: &SMatrix<f64, N, N>, max_variance: f64) -> bool {
    p.iter().all(|v| v.is_finite()) && (0..N).all(|i| (0.0..=max_variance).contains(&p[(i, i)]))
}

/// `P ← Φ·P·Φᵀ + Q` for a sparse Φ given by its non-zero `(row, column, value)` entries.
pub fn predict_covariance<const N: usize>(
    p: &mut SMatrix<f64, N, N>,
    phi: &[(usize, usize, f64)],
    q: &SVector<f64, N>,
) {
    let mut phi_p = SMatrix::<f64, N, N>::zeros();
    for &(i, k, v) in phi {
        for j in 0..N {
            phi_p[(i, j)] += v * p[(k, j)];
        }
    }
    let mut out = SMatrix::<f64, N, N>::zeros();
    for &(j, k, v) in phi {
        for i in 0..N {
            out[(i, j)] += phi_p[(i, k)] * v;
        }
    }
    for i in 0..N {
        out[(i, i)] += q[i];
    }
    symmetrise(&mut out);
    *p = out;
}

/// One measurement update with innovation `y = z − h(x)`, Jacobian `H` and noise `R`:
/// `S = HPHᵀ + R`, `K = PHᵀS⁻¹` (the standard gain form), `x ← x + Ky`,
/// `P ← (I − KH)P(I − KH)ᵀ + KRKᵀ` (Joseph form), symmetrised.
///
/// Refuses, leaving `x` and `P` unchanged, when S is not positive definite or the normalised
/// innovation squared `yᵀS⁻¹y` exceeds `gate`. Returns that NIS on success.
pub fn update<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    y: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: f64,
    what: &'static str,
) -> Result<f64, Rejected> {
    let p_ht = *p * h.transpose();
    let h_p_ht = h * p_ht;
    let s = h_p_ht + r;
    let chol = s.cholesky().ok_or(Rejected::SingularInnovation { what })?;
    let nis = y.dot(&chol.solve(y));
    if !nis.is_finite() {
        return Err(Rejected::SingularInnovation { what });
    }
    // A NaN gate refuses.
    if gate.is_nan() || nis > gate {
        return Err(Rejected::Innovation { what, nis, gate });
    }
    // K = P Hᵀ S⁻¹, as (S⁻¹ H P)ᵀ since S and P are symmetric.
    let k = chol.solve(&p_ht.transpose()).transpose();
    *x += k * y;
    // (I − KH)·P·(I − KH)ᵀ + K·R·Kᵀ, associated so that no N×N×N product is formed: with P
    // symmetric, HP = (PHᵀ)ᵀ, so X = (I − KH)P = P − K(PHᵀ)ᵀ (`reduced`) and
    // X·Hᵀ = PHᵀ − K(HPHᵀ), and the whole is X − (X·Hᵀ − K·R)·Kᵀ: two N×M×N products.
    let reduced = *p - k * p_ht.transpose();
    let x_ht = p_ht - k * h_p_ht;
    let mut joseph = reduced - (x_ht - k * r) * k.transpose();
    symmetrise(&mut joseph);
    *p = joseph;
    Ok(nis)
}

/// What a filter reports about its own health, for the caller's status bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterStatus {
    /// The filter has been initialised from a measurement and produces estimates.
    pub initialised: bool,
    /// Divergence was detected and the filter reset since its last accepted update; cleared by
    /// the next accepted update.
    pub reset: bool,
    /// Resets since the filter was made.
    pub resets: u64,
    /// Measurements refused by the gate or the input checks since the filter was made.
    pub rejected_updates: u64,
    /// Gate refusals in a row (many in a row mean the filter, not the sensor, is wrong).
    pub rejections_in_a_row: u32,
}

impl FilterStatus {
    /// Records a refused update.
    pub fn rejected(&mut self) {
        self.rejected_updates += 1;
        self.rejections_in_a_row = self.rejections_in_a_row.saturating_add(1);
    }

    /// Records an accepted update.
    pub fn accepted(&mut self) {
        self.rejections_in_a_row = 0;
        self.reset = false;
    }

    /// Records a divergence reset: the filter is uninitialised until the next measurement.
    pub fn diverged(&mut self) {
        self.initialised = false;
        self.reset = true;
        self.resets += 1;
        self.rejections_in_a_row = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    #[test]
    fn scalar_update_matches_the_textbook() {
        let mut x = SVector::<f64, 1>::new(0.0);
        let mut p = SMatrix::<f64, 1, 1>::new(4.0);
        let h = SMatrix::<f64, 1, 1>::new(1.0);
        let r = SMatrix::<f64, 1, 1>::new(1.0);
        let nis = update(
            &mut x,
            &mut p,
            &SVector::<f64, 1>::new(5.0),
            &h,
            &r,
            100.0,
            "z",
        )
        .unwrap();
        // K = 4/5, x = 4, P = (1 − 0.8)²·4 + 0.8²·1 = 0.8, NIS = 25/5.
        assert!((x[0] - 4.0).abs() < 1e-12 && (p[(0, 0)] - 0.8).abs() < 1e-12);
        assert!((nis - 5.0).abs() < 1e-12);
    }

    #[test]
    fn gated_update_leaves_state_and_covariance_unchanged() {
        let mut x = Vector2::new(1.0, 2.0);
        let mut p = Matrix2::new(1.0, 0.2, 0.2, 2.0);
        let (x0, p0) = (x, p);
        let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
        let r = SMatrix::<f64, 1, 1>::new(0.01);
        let far = SVector::<f64, 1>::new(100.0);
        assert!(matches!(
            update(&mut x, &mut p, &far, &h, &r, CHI2_999[1], "z"),
            Err(Rejected::Innovation { .. })
        ));
        let bad_r = SMatrix::<f64, 1, 1>::new(-5.0);
        assert!(update(
            &mut x,
            &mut p,
            &SVector::<f64, 1>::new(0.1),
            &h,
            &bad_r,
            10.0,
            "z"
        )
        .is_err());
        assert_eq!((x, p), (x0, p0));
    }

    #[test]
    fn joseph_update_equals_the_textbook_product() {
        let mut x = Vector2::new(0.5, -1.0);
        let mut p = Matrix2::new(2.0, 0.3, 0.3, 1.0);
        let p0 = p;
        let h = SMatrix::<f64, 1, 2>::new(1.0, 2.0);
        let r = SMatrix::<f64, 1, 1>::new(0.5);
        update(
            &mut x,
            &mut p,
            &SVector::<f64, 1>::new(0.2),
            &h,
            &r,
            100.0,
            "z",
        )
        .unwrap();
        let s = (h * p0 * h.transpose())[(0, 0)] + 0.5;
        let k = p0 * h.transpose() / s;
        let a = Matrix2::identity() - k * h;
        let expected = a * p0 * a.transpose() + k * r * k.transpose();
        assert!((p - expected).norm() < 1e-12);
    }

    #[test]
    fn sparse_prediction_equals_the_dense_product() {
        let p = Matrix2::new(2.0, 0.5, 0.5, 1.0);
        let phi = [(0, 0, 1.0), (0, 1, 0.1), (1, 1, 0.9)];
        let dense = Matrix2::new(1.0, 0.1, 0.0, 0.9);
        let mut sparse = p;
        predict_covariance(&mut sparse, &phi, &Vector2::new(0.01, 0.02));
        let expected = dense * p * dense.transpose() + Matrix2::new(0.01, 0.0, 0.0, 0.02);
        assert!((sparse - expected).norm() < 1e-12);
    }
}

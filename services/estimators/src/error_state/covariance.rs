//! The 15-element error state and the propagation of its covariance.
//!
//! Error state, in this order (the order of `shm_types::COVARIANCE_STATES`):
//!
//! | index | error | frame |
//! |---|---|---|
//! | 0–2 | attitude δθ, **local**: `q_true = q ⊗ Exp(δθ)` | body |
//! | 3–5 | velocity δv | ENU |
//! | 6–8 | position δp | ENU |
//! | 9–11 | gyro bias δb_g | body |
//! | 12–14 | accelerometer bias δb_a | body |
//! | 15–17 | GNSS position error δb_p (the receiver's slowly changing error) | ENU |
//!
//! Continuous error dynamics for the local attitude error (Solà, "Quaternion kinematics for the
//! error-state Kalman filter", 2017, §5.3.3), with ω = ω_m − b_g and f = f_m − b_a:
//!
//! `δθ̇ = −[ω]×δθ − δb_g − n_g`, `δv̇ = −R[f]×δθ − R·δb_a − R·n_a`, `δṗ = δv`,
//! `δḃ_g = n_bg`, `δḃ_a = n_ba`, and the GNSS position error a first-order Gauss–Markov
//! process, `δḃ_p = −δb_p/τ + n_p` (its atmosphere terms change over minutes, not from fix to
//! fix: taken as white, 5 fixes a second of it would be read as the body's motion).
//!
//! Discretised over a step with the exact attitude block `Exp(−ω·dt) = R(ω·dt)ᵀ` and first order
//! elsewhere. F is mostly identity and zeros, so `F·P·Fᵀ` is done by 3×3 blocks (about a tenth
//! of the work of two dense 15×15 products, with no allocation).

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::settings::{ImuNoise, InitialSigma};

/// Number of error states.
pub const N: usize = 18;
/// First index of each block.
pub const ATTITUDE: usize = 0;
pub const VELOCITY: usize = 3;
pub const POSITION: usize = 6;
pub const GYRO_BIAS: usize = 9;
pub const ACCEL_BIAS: usize = 12;
pub const GNSS_BIAS: usize = 15;
/// The states a fused state reports (`shm_types::COVARIANCE_STATES`): all but the GNSS error.
pub const REPORTED: usize = 15;

pub type ErrorVector = SVector<f64, N>;
pub type ErrorCovariance = SMatrix<f64, N, N>;

/// The bias-corrected IMU sample of one step, what the covariance propagation takes (the nominal state makes it).
#[derive(Debug, Clone, Copy)]
pub struct CorrectedImu {
    /// ω_m − b_g, body, rad/s.
    pub angular_rate: Vector3<f64>,
    /// f_m − b_a, body, m/s².
    pub specific_force: Vector3<f64>,
}

/// The skew-symmetric (cross-product) matrix of `v`: `skew(v)·x = v × x`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The non-trivial blocks of the error-state transition matrix F of one step.
#[derive(Debug, Clone, Copy)]
pub struct Transition {
    /// ∂δθ⁺/∂δθ = Exp(−ω·dt).
    attitude: Matrix3<f64>,
    /// ∂δv⁺/∂δθ = −R[f]×·dt.
    velocity_attitude: Matrix3<f64>,
    /// ∂δv⁺/∂δb_a = −R·dt.
    velocity_accel_bias: Matrix3<f64>,
    /// ∂δp⁺/∂δv = dt (a scalar times identity).
    dt_s: f64,
    /// ∂δθ⁺/∂δb_g = −this (times identity): dt while the gyro turns the attitude, 0 while it is
    /// held at rest (then a bias error turns nothing).
    gyro_bias_dt_s: f64,
    /// ∂δb_p⁺/∂δb_p = exp(−dt/τ).
    gnss_decay: f64,
}

impl Transition {
    /// F for a step of `dt_s` from attitude `attitude` with the corrected sample `imu`.
    /// `gnss_correlation_s` is τ of the GNSS position error; `gyro_turns` is false while the
    /// attitude is held (not integrated from the gyro), which cuts the gyro bias out of it.
    pub fn new(
        dt_s: f64,
        attitude: &UnitQuaternion<f64>,
        imu: &CorrectedImu,
        gnss_correlation_s: f64,
        gyro_turns: bool,
    ) -> Self {
        let r = attitude.to_rotation_matrix().into_inner();
        Self {
            attitude: Rotation3::from_scaled_axis(-imu.angular_rate * dt_s).into_inner(),
            velocity_attitude: -(r * skew(&imu.specific_force)) * dt_s,
            velocity_accel_bias: -r * dt_s,
            dt_s,
            gyro_bias_dt_s: if gyro_turns { dt_s } else { 0.0 },
            gnss_decay: markov_decay(dt_s, gnss_correlation_s),
        }
    }

    /// `F·M`, computed block-row by block-row.
    pub fn apply(&self, m: &ErrorCovariance) -> ErrorCovariance {
        let row = |i: usize| m.fixed_rows::<3>(i);
        let mut out = *m; // the bias rows are unchanged
        out.fixed_rows_mut::<3>(ATTITUDE)
            .copy_from(&(self.attitude * row(ATTITUDE) - row(GYRO_BIAS) * self.gyro_bias_dt_s));
        out.fixed_rows_mut::<3>(VELOCITY).copy_from(
            &(row(VELOCITY)
                + self.velocity_attitude * row(ATTITUDE)
                + self.velocity_accel_bias * row(ACCEL_BIAS)),
        );
        out.fixed_rows_mut::<3>(POSITION)
            .copy_from(&(row(POSITION) + row(VELOCITY) * self.dt_s));
        out.fixed_rows_mut::<3>(GNSS_BIAS)
            .copy_from(&(row(GNSS_BIAS) * self.gnss_decay));
        out
    }

    /// `F·P·Fᵀ = (F·(F·P)ᵀ)ᵀ`: the block product applied twice.
    pub fn propagate(&self, p: &ErrorCovariance) -> ErrorCovariance {
        self.apply(&self.apply(p).transpose()).transpose()
    }

    /// F as a dense matrix, for checking the block product.
    #[cfg(test)]
    pub fn dense(&self) -> ErrorCovariance {
        self.apply(&ErrorCovariance::identity())
    }
}

/// `exp(−dt/τ)`, 0 for τ = 0 (white).
pub fn markov_decay(dt_s: f64, correlation_s: f64) -> f64 {
    if correlation_s > 0.0 {
        (-dt_s / correlation_s).exp()
    } else {
        0.0
    }
}

/// Adds the process noise of a step of `dt_s`: white gyro and accelerometer noise enter the
/// attitude and velocity errors, the bias walks enter the biases, and the GNSS error of
/// stationary deviation `gnss.0` and correlation time `gnss.1` its exact discrete variance
/// `σ²(1 − e^{−2dt/τ})`. (The accelerometer noise is rotated into ENU by R, which leaves an
/// isotropic covariance unchanged.)
pub fn add_process_noise(p: &mut ErrorCovariance, noise: &ImuNoise, dt_s: f64, gnss: (f64, f64)) {
    let decay = markov_decay(dt_s, gnss.1);
    for i in GNSS_BIAS..GNSS_BIAS + 3 {
        p[(i, i)] += gnss.0 * gnss.0 * (1.0 - decay * decay);
    }
    let blocks = [
        (ATTITUDE, noise.gyro_noise_density),
        (VELOCITY, noise.accel_noise_density),
        (GYRO_BIAS, noise.gyro_bias_walk),
        (ACCEL_BIAS, noise.accel_bias_walk),
    ];
    for (start, density) in blocks {
        for i in start..start + 3 {
            p[(i, i)] += density * density * dt_s;
        }
    }
}

/// The covariance a fresh (or reset) filter starts from. The GNSS error starts at zero: the ENU
/// frame is anchored at the first fix, so the receiver's error is measured from that fix's.
pub fn initial_covariance(sigma: &InitialSigma) -> ErrorCovariance {
    let mut d = ErrorVector::zeros();
    let blocks = [
        (ATTITUDE, sigma.tilt_rad),
        (VELOCITY, sigma.velocity_m_s),
        (POSITION, sigma.position_m),
        (GYRO_BIAS, sigma.gyro_bias_rad_s),
        (ACCEL_BIAS, sigma.accel_bias_m_s2),
    ];
    for (start, s) in blocks {
        d.fixed_rows_mut::<3>(start).fill(s * s);
    }
    d[ATTITUDE + 2] = sigma.yaw_rad * sigma.yaw_rad;
    ErrorCovariance::from_diagonal(&d)
}

/// The covariance reset after injecting an attitude error `dtheta`: the error is now measured
/// from the corrected nominal attitude, `P ← G·P·Gᵀ` with `G = blockdiag(I − [½δθ]×, I)`
/// (Solà §7.2). Only the attitude rows and columns change.
pub fn reset_after_injection(p: &mut ErrorCovariance, dtheta: &Vector3<f64>) {
    let g = Matrix3::identity() - skew(&(dtheta * 0.5));
    let rows = g * p.fixed_rows::<3>(ATTITUDE);
    p.fixed_rows_mut::<3>(ATTITUDE).copy_from(&rows);
    let cols = p.fixed_columns::<3>(ATTITUDE) * g.transpose();
    p.fixed_columns_mut::<3>(ATTITUDE).copy_from(&cols);
}

/// Makes `p` exactly symmetric.
pub fn symmetrise(p: &mut ErrorCovariance) {
    for i in 0..N {
        for j in 0..i {
            let mean = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = mean;
            p[(j, i)] = mean;
        }
    }
}

/// What is wrong with a covariance, if anything: a non-finite entry, a negative variance, or a
/// correlation beyond ±1 (each a necessary condition of positive semi-definiteness, checked in
/// O(n²) every step instead of an eigen-decomposition).
pub fn check(p: &ErrorCovariance) -> Result<(), CovarianceFault> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(CovarianceFault::NonFinite);
    }
    for i in 0..N {
        if p[(i, i)] < 0.0 {
            return Err(CovarianceFault::NegativeVariance { index: i });
        }
        for j in 0..i {
            // 1e-9 relative slack for rounding in the products.
            if p[(i, j)].powi(2) > p[(i, i)] * p[(j, j)] * (1.0 + 1e-9) + 1e-300 {
                return Err(CovarianceFault::Correlation { row: i, column: j });
            }
        }
    }
    Ok(())
}

/// Why the covariance check after a step refused a covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CovarianceFault {
    NonFinite,
    NegativeVariance { index: usize },
    Correlation { row: usize, column: usize },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_transition() -> Transition {
        let attitude = UnitQuaternion::from_euler_angles(0.2, -0.3, 1.1);
        let imu = CorrectedImu {
            angular_rate: Vector3::new(0.5, -0.4, 0.9),
            specific_force: Vector3::new(1.0, -2.0, 9.5),
        };
        Transition::new(0.01, &attitude, &imu, 100.0, true)
    }

    fn sample_covariance() -> ErrorCovariance {
        let a = ErrorCovariance::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1 - 0.5);
        a * a.transpose() + ErrorCovariance::identity()
    }

    #[test]
    fn the_block_product_equals_the_dense_one() {
        let f = sample_transition();
        let p = sample_covariance();
        let dense = f.dense();
        let expected = dense * p * dense.transpose();
        assert!((f.propagate(&p) - expected).abs().max() < 1e-12);
        // And the dense F has the documented blocks.
        assert_eq!(dense[(0, 9)], -0.01);
        assert_eq!(dense[(6, 3)], 0.01);
        assert_eq!(dense[(9, 9)], 1.0);
        assert_eq!(dense[(6, 0)], 0.0);
        assert!((dense[(15, 15)] - (-0.01f64 / 100.0).exp()).abs() < 1e-15);
    }

    #[test]
    fn the_attitude_block_matches_the_error_definition() {
        // A small local error δθ at the start of the step maps to Exp(−ω dt)·δθ at the end:
        // q⊗Exp(δθ)⊗Exp(ω dt) = q⊗Exp(ω dt)⊗Exp(Exp(−ω dt)·δθ).
        let w = Vector3::new(0.5, -0.4, 0.9) * 0.01;
        let d = Vector3::new(1e-6, -2e-6, 3e-6);
        let lhs = UnitQuaternion::from_scaled_axis(d) * UnitQuaternion::from_scaled_axis(w);
        let mapped = Rotation3::from_scaled_axis(-w) * d;
        let rhs = UnitQuaternion::from_scaled_axis(w) * UnitQuaternion::from_scaled_axis(mapped);
        assert!(lhs.angle_to(&rhs) < 1e-15);
    }

    #[test]
    fn the_injection_reset_only_touches_the_attitude_block() {
        let mut p = sample_covariance();
        let before = p;
        reset_after_injection(&mut p, &Vector3::new(0.01, -0.02, 0.03));
        assert_eq!(
            p.fixed_view::<15, 15>(3, 3),
            before.fixed_view::<15, 15>(3, 3)
        );
        assert!(p.fixed_view::<3, 3>(0, 0) != before.fixed_view::<3, 3>(0, 0));
        let g = {
            let mut g = ErrorCovariance::identity();
            g.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Matrix3::identity() - skew(&Vector3::new(0.005, -0.01, 0.015))));
            g
        };
        assert!((p - g * before * g.transpose()).abs().max() < 1e-12);
    }

    #[test]
    fn the_check_finds_broken_covariances() {
        let good = sample_covariance();
        assert_eq!(check(&good), Ok(()));
        let mut bad = good;
        bad[(4, 4)] = -1.0;
        assert_eq!(
            check(&bad),
            Err(CovarianceFault::NegativeVariance { index: 4 })
        );
        let mut bad = good;
        bad[(3, 2)] = 1e6;
        assert_eq!(
            check(&bad),
            Err(CovarianceFault::Correlation { row: 3, column: 2 })
        );
        let mut bad = good;
        bad[(0, 14)] = f64::NAN;
        assert_eq!(check(&bad), Err(CovarianceFault::NonFinite));
    }
}

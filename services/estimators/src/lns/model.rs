//! The LNS model of §6.5 (digest fusion-lns.md §1): the 21-state layout, the transition Φ, the
//! process noise Q, the measurement function h and its Jacobian H.
//!
//! Everything here is in the dissertation's axes: x right, y forward, z up (shmfusion FLU:
//! x_d = −y, y_d = x, z_d = z); α heading (= ψ), β pitch, nose up positive (= −θ), χ roll about
//! the forward axis (= φ). [`to_dissertation_axes`] converts a FLU vector.

use nalgebra::{SMatrix, SVector, Vector3};

/// Number of states.
pub const N: usize = 21;
/// Number of measurements: (ω_x, ω_y, ω_z, a_x, a_y, a_z).
pub const M: usize = 6;

pub type State = SVector<f64, N>;
pub type Covariance = SMatrix<f64, N, N>;
pub type Measurement = SVector<f64, M>;
pub type Jacobian = SMatrix<f64, M, N>;

// State indices (0-based; the digest's table numbers them from 1). Three angle blocks
// (angle, rate, Markov acceleration), the gyro errors ε, three acceleration blocks (n, Markov
// ṅ) and the accelerometer errors ψ. The digest's reconstruction of the garbled Φ (L6244) and
// Q (L6246): the text's "n̈" are the first derivatives ṅ (24 states otherwise), and the ε/ψ
// order follows the measurement.
pub const ALPHA: usize = 0;
pub const ALPHA_RATE: usize = 1;
pub const ALPHA_ACCEL: usize = 2;
pub const BETA: usize = 3;
pub const BETA_RATE: usize = 4;
pub const BETA_ACCEL: usize = 5;
pub const CHI: usize = 6;
pub const CHI_RATE: usize = 7;
pub const CHI_ACCEL: usize = 8;
/// ε_x, ε_y, ε_z.
pub const GYRO_ERROR: usize = 9;
pub const NX: usize = 12;
pub const NX_RATE: usize = 13;
pub const NY: usize = 14;
pub const NY_RATE: usize = 15;
pub const NZ: usize = 16;
pub const NZ_RATE: usize = 17;
/// ψ_x, ψ_y, ψ_z.
pub const ACCEL_ERROR: usize = 18;

/// The angle blocks (angle index) and the acceleration blocks (n index), in the order of the
/// Markov parameters in [`MarkovParameters`].
pub const ANGLE_BLOCKS: [usize; 3] = [ALPHA, BETA, CHI];
pub const ACCEL_BLOCKS: [usize; 3] = [NX, NY, NZ];

/// A FLU vector in the dissertation's axes (x right, y forward, z up).
pub fn to_dissertation_axes(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v.y, v.x, v.z)
}

/// Correlation time τ_j (s) and stationary variance Q_j of one first-order Gauss–Markov state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Markov {
    pub tau_s: f64,
    pub variance: f64,
}

impl Markov {
    /// `E_j = exp(−Δt/τ_j)` (L6252).
    pub fn decay(&self, dt_s: f64) -> f64 {
        (-dt_s / self.tau_s).exp()
    }

    /// `(1 − E_j²)·Q_j`, the exact discrete variance of the process over Δt.
    pub fn step_variance(&self, dt_s: f64) -> f64 {
        (1.0 - self.decay(dt_s).powi(2)) * self.variance
    }
}

/// The Markov parameters of the six channels j ∈ {α, β, χ, n_x, n_y, n_z} (L6254: "chosen on the
/// physical model"; the text gives no values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkovParameters {
    /// α̈, β̈, χ̈ (rad/s²)².
    pub angles: [Markov; 3],
    /// ṅ_x, ṅ_y, ṅ_z (m/s³)².
    pub accelerations: [Markov; 3],
}

/// The non-zero entries of Φ for step `dt_s`: `[1 Δt 0; 0 1 Δt; 0 0 E]` per angle block,
/// identity for the errors, `[1 Δt; 0 E]` per acceleration block.
pub fn transition(dt_s: f64, markov: &MarkovParameters) -> [(usize, usize, f64); 33] {
    let mut phi = [(0, 0, 0.0); 33];
    let mut k = 0;
    let mut put = |i: usize, j: usize, v: f64| {
        phi[k] = (i, j, v);
        k += 1;
    };
    for (b, m) in ANGLE_BLOCKS.iter().zip(&markov.angles) {
        put(*b, *b, 1.0);
        put(*b, b + 1, dt_s);
        put(b + 1, b + 1, 1.0);
        put(b + 1, b + 2, dt_s);
        put(b + 2, b + 2, m.decay(dt_s));
    }
    for (b, m) in ACCEL_BLOCKS.iter().zip(&markov.accelerations) {
        put(*b, *b, 1.0);
        put(*b, b + 1, dt_s);
        put(b + 1, b + 1, m.decay(dt_s));
    }
    for i in 0..3 {
        put(GYRO_ERROR + i, GYRO_ERROR + i, 1.0);
        put(ACCEL_ERROR + i, ACCEL_ERROR + i, 1.0);
    }
    phi
}

/// `x ← Φ·x` for the entries of [`transition`].
pub fn propagate(x: &State, phi: &[(usize, usize, f64)]) -> State {
    let mut out = State::zeros();
    for &(i, j, v) in phi {
        out[i] += v * x[j];
    }
    out
}

/// How the angle rates map onto the body rates in h1–h3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kinematics {
    /// (6.17) as printed: `α̇ = ω_z`, `χ̇ = ω_y` ("yaw rate independent of the other rates",
    /// L6188), `β̇ = ω_x cosχ + ω_z sinχ`. Turning while pitched leaks `α̇·sinβ` into roll.
    #[default]
    Seed,
    /// Beyond the seed: the exact rates of the heading–pitch–roll (z, x, y) sequence that the
    /// accelerometer rows of (6.17) already use: `ω_x = β̇ cosχ − α̇ cosβ sinχ`,
    /// `ω_y = χ̇ + α̇ sinβ`, `ω_z = β̇ sinχ + α̇ cosβ cosχ`.
    Exact,
}

/// The measurement function h(x) (φ_i of L6248), with the digest's sign fix: the text's h6
/// starts with `n_z·sinχ`; only `n_x·sinχ` makes h4–h6 the inverse of (6.17) (fusion-lns.md
/// §1.3, \[GARBLED\]).
pub fn measure(x: &State, g: f64) -> Measurement {
    measure_with(x, g, Kinematics::Seed)
}

/// [`measure`] with a choice of [`Kinematics`] for the gyro rows.
pub fn measure_with(x: &State, g: f64, kinematics: Kinematics) -> Measurement {
    let (sb, cb) = x[BETA].sin_cos();
    let (sc, cc) = x[CHI].sin_cos();
    let big_g = x[NZ] + g;
    let (nx, ny) = (x[NX], x[NY]);
    let lateral = ny * sb - big_g * cb;
    let (da, db, dc) = (x[ALPHA_RATE], x[BETA_RATE], x[CHI_RATE]);
    let rates = match kinematics {
        Kinematics::Seed => Vector3::new((db - da * sc) / cc, dc, da),
        Kinematics::Exact => {
            Vector3::new(db * cc - da * cb * sc, dc + da * sb, db * sc + da * cb * cc)
        }
    };
    Measurement::new(
        rates.x + x[GYRO_ERROR],
        rates.y + x[GYRO_ERROR + 1],
        rates.z + x[GYRO_ERROR + 2],
        nx * cc + lateral * sc + x[ACCEL_ERROR],
        ny * cb + big_g * sb + x[ACCEL_ERROR + 1],
        nx * sc - lateral * cc + x[ACCEL_ERROR + 2],
    )
}

/// H = ∂h/∂x at `x`, the non-zero entries of the digest's §1.3 (\[CHK\] sympy there).
pub fn jacobian(x: &State, g: f64) -> Jacobian {
    jacobian_with(x, g, Kinematics::Seed)
}

/// [`jacobian`] with a choice of [`Kinematics`] for the gyro rows.
pub fn jacobian_with(x: &State, g: f64, kinematics: Kinematics) -> Jacobian {
    let (sb, cb) = x[BETA].sin_cos();
    let (sc, cc) = x[CHI].sin_cos();
    let big_g = x[NZ] + g;
    let (nx, ny) = (x[NX], x[NY]);
    let along = ny * cb + big_g * sb;
    let lateral = ny * sb - big_g * cb;
    let (da, db) = (x[ALPHA_RATE], x[BETA_RATE]);
    let mut h = Jacobian::zeros();
    match kinematics {
        Kinematics::Seed => {
            h[(0, ALPHA_RATE)] = -sc / cc;
            h[(0, BETA_RATE)] = 1.0 / cc;
            h[(0, CHI)] = (db * sc - da) / (cc * cc);
            h[(1, CHI_RATE)] = 1.0;
            h[(2, ALPHA_RATE)] = 1.0;
        }
        Kinematics::Exact => {
            h[(0, ALPHA_RATE)] = -cb * sc;
            h[(0, BETA)] = da * sb * sc;
            h[(0, BETA_RATE)] = cc;
            h[(0, CHI)] = -db * sc - da * cb * cc;
            h[(1, ALPHA_RATE)] = sb;
            h[(1, BETA)] = da * cb;
            h[(1, CHI_RATE)] = 1.0;
            h[(2, ALPHA_RATE)] = cb * cc;
            h[(2, BETA)] = -da * sb * cc;
            h[(2, BETA_RATE)] = sc;
            h[(2, CHI)] = db * cc - da * cb * sc;
        }
    }
    h[(0, GYRO_ERROR)] = 1.0;
    h[(1, GYRO_ERROR + 1)] = 1.0;
    h[(2, GYRO_ERROR + 2)] = 1.0;
    h[(3, BETA)] = along * sc;
    h[(3, CHI)] = -nx * sc + lateral * cc;
    h[(3, NX)] = cc;
    h[(3, NY)] = sb * sc;
    h[(3, NZ)] = -cb * sc;
    h[(3, ACCEL_ERROR)] = 1.0;
    h[(4, BETA)] = -ny * sb + big_g * cb;
    h[(4, NY)] = cb;
    h[(4, NZ)] = sb;
    h[(4, ACCEL_ERROR + 1)] = 1.0;
    h[(5, BETA)] = -along * cc;
    h[(5, CHI)] = nx * cc + lateral * sc;
    h[(5, NX)] = sc;
    h[(5, NY)] = -sb * cc;
    h[(5, NZ)] = cb * cc;
    h[(5, ACCEL_ERROR + 2)] = 1.0;
    h
}

/// The kinematic model (6.17): true acceleration n in the trajectory frame from the apparent
/// acceleration a (dissertation body axes), pitch β and roll χ.
pub fn trajectory_acceleration(a: &Vector3<f64>, beta: f64, chi: f64, g: f64) -> Vector3<f64> {
    let (sb, cb) = beta.sin_cos();
    let (sc, cc) = chi.sin_cos();
    Vector3::new(
        a.x * cc + a.z * sc,
        a.x * sb * sc + a.y * cb - a.z * sb * cc,
        -a.x * cb * sc + a.y * sb + a.z * cb * cc - g,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const G_SEED: f64 = 9.8106;

    fn t13_state() -> State {
        let mut x = State::zeros();
        x[ALPHA] = 0.3;
        x[ALPHA_RATE] = 0.05;
        x[BETA] = 0.1;
        x[BETA_RATE] = 0.02;
        x[CHI] = -0.2;
        x[CHI_RATE] = 0.01;
        x.fixed_rows_mut::<3>(GYRO_ERROR)
            .copy_from(&Vector3::new(0.001, -0.002, 0.003));
        x[NX] = 0.2;
        x[NY] = 0.5;
        x[NZ] = -0.1;
        x.fixed_rows_mut::<3>(ACCEL_ERROR)
            .copy_from(&Vector3::new(0.01, 0.02, -0.03));
        x
    }

    // Digest fusion-lns.md §7, T13 (with the corrected h6).
    #[test]
    fn t13_measurement_function() {
        let h = measure(&t13_state(), G_SEED);
        let expected = [0.0315423, 0.008, 0.053, 2.1156568, 1.4869445, 9.3508334];
        for (got, want) in h.iter().zip(expected) {
            assert!((got - want).abs() < 5e-7, "{got} vs {want}");
        }
    }

    // T14: h4..6 inverts (6.17) for any a, β, χ (zero biases).
    #[test]
    fn t14_round_trip_through_the_kinematic_model() {
        for &(a, beta, chi) in &[
            (Vector3::new(0.3, -1.2, 9.9), 0.2, -0.4),
            (Vector3::new(-2.0, 0.7, 8.1), -0.6, 0.9),
            (Vector3::new(0.0, 0.0, G_SEED), 0.0, 0.0),
        ] {
            let n = trajectory_acceleration(&a, beta, chi, G_SEED);
            let mut x = State::zeros();
            x[BETA] = beta;
            x[CHI] = chi;
            x[NX] = n.x;
            x[NY] = n.y;
            x[NZ] = n.z;
            let h = measure(&x, G_SEED);
            assert!((h.fixed_rows::<3>(3) - a).norm() < 1e-12);
        }
    }

    // T15: E = exp(−0.01/1) = 0.990050, 1 − E² = 0.019801.
    #[test]
    fn t15_markov_decay() {
        let m = Markov {
            tau_s: 1.0,
            variance: 1.0,
        };
        assert!((m.decay(0.01) - 0.990050).abs() < 1e-6);
        assert!((m.step_variance(0.01) - 0.019801).abs() < 1e-6);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let x = t13_state();
        for kinematics in [Kinematics::Seed, Kinematics::Exact] {
            let h = jacobian_with(&x, G_SEED, kinematics);
            for j in 0..N {
                let step = 1e-6;
                let mut up = x;
                up[j] += step;
                let mut down = x;
                down[j] -= step;
                let column = (measure_with(&up, G_SEED, kinematics)
                    - measure_with(&down, G_SEED, kinematics))
                    / (2.0 * step);
                assert!(
                    (column - h.column(j)).norm() < 1e-7,
                    "{kinematics:?} column {j}"
                );
            }
        }
    }

    #[test]
    fn exact_kinematics_invert_the_euler_rates() {
        // Body rates of the z-x-y sequence: α̇ about z, then β̇ about the new x, then χ̇ about y.
        let (beta, chi) = (0.3f64, -0.4f64);
        let (da, db, dc) = (0.2, -0.1, 0.05);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), beta);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), chi);
        let w = ry.inverse()
            * (rx.inverse() * Vector3::new(0.0, 0.0, da) + Vector3::new(db, 0.0, 0.0))
            + Vector3::new(0.0, dc, 0.0);
        let mut x = State::zeros();
        x[BETA] = beta;
        x[CHI] = chi;
        x[ALPHA_RATE] = da;
        x[BETA_RATE] = db;
        x[CHI_RATE] = dc;
        let h = measure_with(&x, G_SEED, Kinematics::Exact);
        assert!((h.fixed_rows::<3>(0) - w).norm() < 1e-12);
    }

    #[test]
    fn transition_is_the_block_structure() {
        let markov = MarkovParameters {
            angles: [Markov {
                tau_s: 1.0,
                variance: 1.0,
            }; 3],
            accelerations: [Markov {
                tau_s: 2.0,
                variance: 1.0,
            }; 3],
        };
        let mut x = State::zeros();
        x[BETA_RATE] = 1.0;
        x[BETA_ACCEL] = 2.0;
        x[NY_RATE] = 3.0;
        x[GYRO_ERROR] = 0.5;
        let y = propagate(&x, &transition(0.1, &markov));
        assert!((y[BETA] - 0.1).abs() < 1e-15);
        assert!((y[BETA_RATE] - 1.2).abs() < 1e-15);
        assert!((y[BETA_ACCEL] - 2.0 * (-0.1f64).exp()).abs() < 1e-15);
        assert!((y[NY] - 0.3).abs() < 1e-15);
        assert!((y[NY_RATE] - 3.0 * (-0.05f64).exp()).abs() < 1e-15);
        assert_eq!(y[GYRO_ERROR], 0.5);
    }
}

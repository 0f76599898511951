//! The noise model of eq. 3.81 fitted to an Allan deviation, and what follows from it (§3.4):
//!
//! σ²(τ) ≈ R²τ²/2 + K²τ/3 + B²·2ln2/π + N²/τ + 3Q²/τ²
//!
//! The model is linear in the squared coefficients, so each step is a linear weighted least
//! squares. The seed (3.86) weights the squared residual of σ² by 1/σ² and then re-weights by
//! the model (3.87); here every step weights it by (independent differences)/p(τ)², i.e. it fits
//! the relative error of the variance, each point as much as its statistics allow, and
//! re-weights by the current model p(τ) until the coefficients settle (iteratively reweighted
//! least squares). Coefficients are squares, so they are constrained to be ≥ 0: with at most five
//! terms every subset of active terms is tried and the best feasible one kept, which is the
//! exact non-negative least-squares solution.

use nalgebra::{DMatrix, DVector};

use super::AllanPoint;

/// 2ln2/π: σ²/B² on the flat of the bias-instability term; √ of it is the 0.664 of the text.
pub const FLICKER_FACTOR: f64 = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;

/// Which of the optional terms to fit besides N, B and K.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FitTerms {
    /// R: rate ramp (slope +1).
    pub ramp: bool,
    /// Q: quantization (slope −1).
    pub quantization: bool,
}

/// Fitted coefficients, in the units of the data: N per √s, B, K per √s (·/s^1.5 for a rate),
/// R per s, Q·s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllanFit {
    pub n: f64,
    pub b: f64,
    pub k: f64,
    pub r: Option<f64>,
    pub q: Option<f64>,
    /// τ_opt = √3·N/K (3.85); None when no random walk was found (K = 0).
    pub tau_opt_s: Option<f64>,
    /// σ²_min ≈ 2KN/√3 + B²·2ln2/π (3.85).
    pub min_var: f64,
}

impl AllanFit {
    /// The fitted σ²(τ).
    pub fn variance(&self, tau: f64) -> f64 {
        self.terms(tau).iter().map(|(_, v)| v).sum()
    }

    /// Each term's contribution to σ²(τ), named by its coefficient.
    pub fn terms(&self, tau: f64) -> Vec<(&'static str, f64)> {
        let mut terms = vec![
            ("N", self.n * self.n / tau),
            ("B", self.b * self.b * FLICKER_FACTOR),
            ("K", self.k * self.k * tau / 3.0),
        ];
        if let Some(r) = self.r {
            terms.push(("R", r * r * tau * tau / 2.0));
        }
        if let Some(q) = self.q {
            terms.push(("Q", 3.0 * q * q / (tau * tau)));
        }
        terms
    }
}

/// The text's read-off values (§2): N = σ(1 s), K = σ(3 s), B = σ_min/0.664, interpolated
/// log-log between the computed points (None outside their range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOffs {
    pub n_at_1s: Option<f64>,
    pub k_at_3s: Option<f64>,
    pub b_from_min: Option<f64>,
    pub tau_min_s: Option<f64>,
}

pub fn read_offs(points: &[AllanPoint]) -> ReadOffs {
    let at = |tau: f64| {
        points.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            (a.tau_s <= tau && tau <= b.tau_s).then(|| {
                let t = (tau / a.tau_s).ln() / (b.tau_s / a.tau_s).ln();
                (a.adev.ln() + t * (b.adev / a.adev).ln()).exp()
            })
        })
    };
    let min = points.iter().min_by(|a, b| a.adev.total_cmp(&b.adev));
    ReadOffs {
        n_at_1s: at(1.0),
        k_at_3s: at(3.0),
        b_from_min: min.map(|p| p.adev / FLICKER_FACTOR.sqrt()),
        tau_min_s: min.map(|p| p.tau_s),
    }
}

/// The basis of each coefficient's square, in the order N, B, K, R, Q.
fn basis(tau: f64) -> [f64; 5] {
    [
        1.0 / tau,
        FLICKER_FACTOR,
        tau / 3.0,
        tau * tau / 2.0,
        3.0 / (tau * tau),
    ]
}

const ITERATIONS: usize = 30;

/// Sweeps the SVD may take; a handful of columns converge in tens.
const SVD_ITERATIONS: usize = 10_000;

/// Fits eq. 3.81 to the points. Needs at least as many points as terms.
///
/// The fit runs in units where the largest deviation and the (geometric) middle cluster time
/// are 1, and the coefficients are scaled back: so no extreme but finite input (σ = 1e-160,
/// whose σ² is below the smallest double; a rate of 1e-300 Hz, whose τ² overflows) turns
/// into zeros, infinities or NaN inside the least squares.
pub fn fit(points: &[AllanPoint], terms: FitTerms) -> Result<AllanFit, String> {
    let active: Vec<usize> = [0, 1, 2]
        .into_iter()
        .chain(terms.ramp.then_some(3))
        .chain(terms.quantization.then_some(4))
        .collect();
    let usable = |p: &&AllanPoint| {
        p.adev.is_finite()
            && p.adev > 0.0
            && p.tau_s.is_finite()
            && p.tau_s > 0.0
            && p.independent.is_finite()
            && p.independent > 0.0
    };
    let points: Vec<&AllanPoint> = points.iter().filter(usable).collect();
    let too_few = |usable: usize| {
        format!(
            "too few cluster times to fit {} noise terms: {usable} usable (need a longer input)",
            active.len()
        )
    };
    if points.len() < active.len() {
        return Err(too_few(points.len()));
    }
    let sigma_ref = points.iter().map(|p| p.adev).fold(0.0, f64::max);
    let tau_ref = (points.iter().map(|p| p.tau_s.ln()).sum::<f64>() / points.len() as f64).exp();
    // Points more than ~150 decades below the largest would square to nothing: not usable.
    let scaled: Vec<AllanPoint> = points
        .iter()
        .map(|p| AllanPoint {
            tau_s: p.tau_s / tau_ref,
            adev: p.adev / sigma_ref,
            ..**p
        })
        .filter(|p| (p.adev * p.adev).is_normal() && p.tau_s.is_normal())
        .collect();
    if scaled.len() < active.len() {
        return Err(too_few(scaled.len()));
    }
    let scaled: Vec<&AllanPoint> = scaled.iter().collect();
    let [n2, b2, k2, r2, q2] = fit_unit(&scaled, &active);
    // Back to the data's units, root first so that nothing squares out of range.
    let (n, b, k) = (n2.sqrt(), b2.sqrt(), k2.sqrt());
    let root_tau = tau_ref.sqrt();
    Ok(AllanFit {
        n: n * root_tau * sigma_ref,
        b: b * sigma_ref,
        k: k / root_tau * sigma_ref,
        r: terms.ramp.then(|| r2.sqrt() / tau_ref * sigma_ref),
        q: terms.quantization.then(|| q2.sqrt() * tau_ref * sigma_ref),
        tau_opt_s: (k > 0.0).then(|| 3f64.sqrt() * n / k * tau_ref),
        min_var: (2.0 * k * n / 3f64.sqrt() + b2 * FLICKER_FACTOR) * sigma_ref * sigma_ref,
    })
}

/// The squared coefficients (N², B², K², R², Q²) fitted to points of moderate size.
fn fit_unit(points: &[&AllanPoint], active: &[usize]) -> [f64; 5] {
    let measured: Vec<f64> = points.iter().map(|p| p.adev * p.adev).collect();
    let mut model = measured.clone();
    let mut coefficients = [0.0; 5];
    for _ in 0..ITERATIONS {
        let weights: Vec<f64> = points
            .iter()
            .zip(&model)
            .zip(&measured)
            .map(|((p, m), s)| p.independent / m.max(s * 1e-6).powi(2))
            .collect();
        let next = non_negative_least_squares(points, &measured, &weights, active);
        let change = next
            .iter()
            .zip(coefficients)
            .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        coefficients = next;
        model = points
            .iter()
            .map(|p| {
                basis(p.tau_s)
                    .iter()
                    .zip(coefficients)
                    .map(|(f, c)| f * c)
                    .sum()
            })
            .collect();
        if change < 1e-12 {
            break;
        }
    }
    coefficients
}

/// min Σ w (s − Σ c_j f_j)² over c ≥ 0, by trying every subset of the active terms.
fn non_negative_least_squares(
    points: &[&AllanPoint],
    measured: &[f64],
    weights: &[f64],
    active: &[usize],
) -> [f64; 5] {
    let mut best: Option<(f64, [f64; 5])> = None;
    for mask in 1u32..(1 << active.len()) {
        let chosen: Vec<usize> = active
            .iter()
            .enumerate()
            .filter(|(i, _)| mask & (1 << i) != 0)
            .map(|(_, j)| *j)
            .collect();
        // Columns scaled to unit norm: the basis spans many decades of τ.
        let mut design = DMatrix::zeros(points.len(), chosen.len());
        let mut target = DVector::zeros(points.len());
        for (row, ((p, s), w)) in points.iter().zip(measured).zip(weights).enumerate() {
            let f = basis(p.tau_s);
            for (col, j) in chosen.iter().enumerate() {
                design[(row, col)] = w.sqrt() * f[*j];
            }
            target[row] = w.sqrt() * s;
        }
        let norms: Vec<f64> = design
            .column_iter()
            .map(|c| c.norm().max(f64::MIN_POSITIVE))
            .collect();
        for (col, norm) in norms.iter().enumerate() {
            design.column_mut(col).scale_mut(1.0 / norm);
        }
        // Bounded: an SVD of non-finite entries would not converge (nalgebra's `svd` then
        // iterates without end or panics).
        if design.iter().chain(target.iter()).any(|x| !x.is_finite()) {
            continue;
        }
        let Some(svd) = design
            .clone()
            .try_svd(true, true, f64::EPSILON * 5.0, SVD_ITERATIONS)
        else {
            continue;
        };
        let Ok(solution) = svd.solve(&target, 1e-14) else {
            continue;
        };
        if solution.iter().any(|c| *c < 0.0) {
            continue;
        }
        let residual = (&design * &solution - &target).norm_squared();
        if best.as_ref().is_none_or(|(r, _)| residual < *r) {
            let mut coefficients = [0.0; 5];
            for ((j, c), norm) in chosen.iter().zip(solution.iter()).zip(&norms) {
                coefficients[*j] = c / norm;
            }
            best = Some((residual, coefficients));
        }
    }
    best.map(|(_, c)| c).unwrap_or([0.0; 5])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points_from(variance: impl Fn(f64) -> f64) -> Vec<AllanPoint> {
        (0..60)
            .map(|j| {
                let tau = 0.01 * 10f64.powf(j as f64 / 10.0);
                AllanPoint {
                    m: j + 1,
                    tau_s: tau,
                    adev: variance(tau).sqrt(),
                    terms: 1000,
                    independent: 1000.0 / (j + 1) as f64,
                }
            })
            .collect()
    }

    #[test]
    fn recovers_the_gemini_x_polynomial() {
        // (3.88) run 1, X: p² = (0.0012461τ + 8.3072 + 114.9283/τ)·1e-8 → Table 3.2.
        let points = points_from(|t| (0.0012461 * t + 8.3072 + 114.9283 / t) * 1e-8);
        let fit = fit(&points, FitTerms::default()).unwrap();
        // Exact recovery of the polynomial...
        assert!(
            (fit.k * fit.k / 3.0 / 0.0012461e-8 - 1.0).abs() < 1e-9,
            "K {}",
            fit.k
        );
        assert!(
            (fit.b * fit.b * FLICKER_FACTOR / 8.3072e-8 - 1.0).abs() < 1e-9,
            "B {}",
            fit.b
        );
        assert!(
            (fit.n * fit.n / 114.9283e-8 - 1.0).abs() < 1e-9,
            "N {}",
            fit.n
        );
        // ...and the table's values to their printed digits (B: 4.3389 for the printed 4.3377).
        assert!((fit.k / 6.1142e-6 - 1.0).abs() < 1e-4, "K {}", fit.k);
        assert!((fit.b / 4.3377e-4 - 1.0).abs() < 5e-4, "B {}", fit.b);
        assert!((fit.n / 10.7204e-4 - 1.0).abs() < 1e-4, "N {}", fit.n);
        let with_all = super::fit(
            &points,
            FitTerms {
                ramp: true,
                quantization: true,
            },
        )
        .unwrap();
        assert!(
            with_all.r.unwrap() < 1e-9 && with_all.q.unwrap() < 1e-9,
            "{with_all:?}"
        );
        assert!((with_all.n / fit.n - 1.0).abs() < 1e-6);
    }

    #[test]
    fn optimal_averaging_time_of_table_3_2_means() {
        // (3.85) on the X and Z means: 279.2 s / 9.632e-8 and 368.7 s / 11.368e-8 (the digest's
        // check of the text's 9.6366e-8 and 11.3729e-8).
        for (k, b, n, tau, var) in [
            (6.5381e-6, 4.4749e-4, 10.5398e-4, 279.2, 9.632e-8),
            (8.1661e-6, 4.6954e-4, 17.3839e-4, 368.7, 11.368e-8),
        ] {
            let points = points_from(|t| k * k * t / 3.0 + b * b * FLICKER_FACTOR + n * n / t);
            let fit = fit(&points, FitTerms::default()).unwrap();
            assert!(
                (fit.tau_opt_s.unwrap() - tau).abs() < 0.05,
                "{:?}",
                fit.tau_opt_s
            );
            assert!((fit.min_var / var - 1.0).abs() < 5e-4, "{}", fit.min_var);
        }
    }

    #[test]
    fn ramp_and_quantization_when_asked() {
        let (r, q) = (2e-5, 3e-4);
        let points = points_from(|t| r * r * t * t / 2.0 + 1e-6 / t + 3.0 * q * q / (t * t));
        let fit = fit(
            &points,
            FitTerms {
                ramp: true,
                quantization: true,
            },
        )
        .unwrap();
        assert!((fit.r.unwrap() / r - 1.0).abs() < 1e-6, "{fit:?}");
        assert!((fit.q.unwrap() / q - 1.0).abs() < 1e-6, "{fit:?}");
        assert!(fit.b < 1e-9 && fit.k < 1e-9, "{fit:?}");
        assert!((fit.n / 1e-3 - 1.0).abs() < 1e-6);
        assert!(fit.tau_opt_s.is_none() || fit.k > 0.0);
    }

    #[test]
    fn read_offs_of_a_white_noise_line() {
        // σ = 0.01/√τ: N = σ(1 s) = 0.01, σ(3 s) = 0.01/√3.
        let points = points_from(|t| 1e-4 / t);
        let r = read_offs(&points);
        assert!((r.n_at_1s.unwrap() - 0.01).abs() < 1e-9);
        assert!((r.k_at_3s.unwrap() - 0.01 / 3f64.sqrt()).abs() < 1e-9);
        assert!((FLICKER_FACTOR.sqrt() - 0.664).abs() < 5e-4);
    }

    #[test]
    fn extreme_but_finite_scales_fit_as_well() {
        // Issue 13: σ = 1e-160 data and a rate of 1e-300 Hz panicked in the SVD.
        let (k, b, n) = (6.5381e-6, 4.4749e-4, 10.5398e-4);
        let reference = fit(
            &points_from(|t| k * k * t / 3.0 + b * b * FLICKER_FACTOR + n * n / t),
            FitTerms::default(),
        )
        .unwrap();
        for (sigma, time) in [
            (1e-160, 1.0),
            (1e150, 1.0),
            (1.0, 1e300),
            (1.0, 1e-300),
            (1e-160, 1e300),
        ] {
            let points: Vec<AllanPoint> =
                points_from(|t| k * k * t / 3.0 + b * b * FLICKER_FACTOR + n * n / t)
                    .into_iter()
                    .map(|p| AllanPoint {
                        tau_s: p.tau_s * time,
                        adev: p.adev * sigma,
                        ..p
                    })
                    .collect();
            let fit = fit(
                &points,
                FitTerms {
                    ramp: true,
                    quantization: true,
                },
            )
            .unwrap();
            // The same fit in other units: N scales with σ·√τ, B with σ, K with σ/√τ.
            let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-6;
            assert!(
                close(fit.n, reference.n * sigma * time.sqrt()),
                "{sigma} {time}: {fit:?}"
            );
            assert!(close(fit.b, reference.b * sigma), "{sigma} {time}: {fit:?}");
            assert!(
                close(fit.k, reference.k * sigma / time.sqrt()),
                "{sigma} {time}: {fit:?}"
            );
            assert!(close(
                fit.tau_opt_s.unwrap(),
                reference.tau_opt_s.unwrap() * time
            ));
        }
        // Non-finite points are left out, never fed to the SVD.
        let mut points = points_from(|t| 1e-4 / t);
        points[3].adev = f64::INFINITY;
        points[4].tau_s = f64::NAN;
        points[5].independent = f64::NAN;
        assert!(fit(&points, FitTerms::default()).is_ok());
    }

    #[test]
    fn too_few_points() {
        let points = points_from(|t| 1.0 / t);
        assert!(fit(&points[..2], FitTerms::default())
            .unwrap_err()
            .contains("too few"));
    }
}

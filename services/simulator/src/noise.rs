//! The random error of one sensor axis (dissertation §1.4, recipe §1.6 of the errors digest):
//! turn-on bias, white noise, bias instability as a first-order Markov process, random walk of
//! the output's rate, and a temperature coefficient.
//!
//! Every process is discretised exactly for the actual step `dt`, so a driver whose ticks jitter
//! and an offline run at another rate both produce the configured spectra:
//! * white noise of density N (unit/√Hz): per-sample σ = N/√dt = N·√rate (Allan: N/√τ);
//! * Markov, variance q², correlation time τ_C: x ← φx + q√(1 − φ²)·w with φ = e^(−dt/τ_C);
//! * random walk K (unit/√s): x ← x + K√dt·w (Allan: K√(τ/3)).

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// Allan deviation at the peak of a first-order Markov process of standard deviation q is
/// q/1.618 (the read-off σ_MN = 1.618·σ_A,MN, L3018).
pub const MARKOV_PEAK_RATIO: f64 = 1.618;
/// Bias instability B is read as B = σ_A,flat/0.664 (L2973).
pub const FLICKER_FLOOR_RATIO: f64 = 0.664;

/// The random-error figures of one axis, in the axis's SI unit (m/s², rad/s, µT, ...).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseFigures {
    /// White-noise density N, unit/√Hz (VRW for accelerometers, ARW for gyros).
    pub white_density: f64,
    /// Bias instability B, unit: the Allan deviation's flat level is 0.664·B.
    pub bias_instability: f64,
    /// Correlation time τ_C of the Markov process that models the bias instability, s. Its
    /// Allan deviation peaks (flat hump) at τ ≈ τ_C/0.529.
    pub bias_correlation_s: f64,
    /// Random walk of the output K (acceleration or rate random walk), unit/√s.
    pub random_walk: f64,
    /// Standard deviation of the turn-on bias, unit: one constant per run (δa_SB, L2775).
    pub turn_on_bias_sigma: f64,
    /// Standard deviation of the temperature coefficient of the bias, unit/°C, drawn per run.
    pub temperature_coefficient_sigma: f64,
    /// Standard deviation of the scale-factor error left after calibration, as a fraction,
    /// drawn per run (δk of eq. 3.15; 0 for an ideal scale).
    pub scale_factor_sigma: f64,
}

impl NoiseFigures {
    /// The standard deviation of the Markov process whose Allan peak equals the flicker floor
    /// 0.664·B: q = 1.618·0.664·B.
    pub fn markov_sigma(&self) -> f64 {
        MARKOV_PEAK_RATIO * FLICKER_FLOOR_RATIO * self.bias_instability
    }
}

/// The running random error of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisNoise {
    figures: NoiseFigures,
    turn_on_bias: f64,
    temperature_coefficient: f64,
    markov: f64,
    walk: f64,
    scale_error: f64,
}

impl AxisNoise {
    /// Draws the per-run constants and starts the Markov process in its stationary state.
    pub fn new(figures: NoiseFigures, rng: &mut impl Rng) -> Self {
        let turn_on_bias = figures.turn_on_bias_sigma * normal(rng);
        let temperature_coefficient = figures.temperature_coefficient_sigma * normal(rng);
        let markov = figures.markov_sigma() * normal(rng);
        // Drawn only when there is one, so the other devices' streams stay as they were.
        let scale_error = if figures.scale_factor_sigma > 0.0 {
            figures.scale_factor_sigma * normal(rng)
        } else {
            0.0
        };
        Self {
            figures,
            turn_on_bias,
            temperature_coefficient,
            markov,
            walk: 0.0,
            scale_error,
        }
    }

    /// This run's scale-factor error, as a fraction of the true value.
    pub fn scale_error(&self) -> f64 {
        self.scale_error
    }

    pub fn figures(&self) -> &NoiseFigures {
        &self.figures
    }

    /// The bias this run started with (turn-on), unit.
    pub fn turn_on_bias(&self) -> f64 {
        self.turn_on_bias
    }

    /// The error of the next sample, `dt` seconds after the previous one, at `temperature_delta`
    /// °C from the sensor's reference temperature.
    pub fn step(&mut self, dt: f64, temperature_delta: f64, rng: &mut impl Rng) -> f64 {
        let f = &self.figures;
        let dt = dt.max(f64::MIN_POSITIVE);
        if f.bias_instability > 0.0 && f.bias_correlation_s > 0.0 {
            let phi = (-dt / f.bias_correlation_s).exp();
            self.markov =
                phi * self.markov + f.markov_sigma() * (1.0 - phi * phi).sqrt() * normal(rng);
        }
        if f.random_walk > 0.0 {
            self.walk += f.random_walk * dt.sqrt() * normal(rng);
        }
        let white = if f.white_density > 0.0 {
            f.white_density / dt.sqrt() * normal(rng)
        } else {
            0.0
        };
        self.turn_on_bias
            + self.temperature_coefficient * temperature_delta
            + self.markov
            + self.walk
            + white
    }
}

/// One standard normal draw.
pub fn normal(rng: &mut impl Rng) -> f64 {
    rng.sample(StandardNormal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    #[test]
    fn white_noise_sigma_follows_the_step() {
        let figures = NoiseFigures {
            white_density: 0.01,
            ..Default::default()
        };
        let mut rng = stream(1, "t");
        let mut axis = AxisNoise::new(figures, &mut rng);
        let n = 40_000;
        let dt = 0.01;
        let var: f64 = (0..n)
            .map(|_| axis.step(dt, 0.0, &mut rng).powi(2))
            .sum::<f64>()
            / n as f64;
        let expected = 0.01 / dt.sqrt();
        assert!((var.sqrt() / expected - 1.0).abs() < 0.02, "{}", var.sqrt());
    }

    #[test]
    fn markov_variance_is_stationary_whatever_the_step() {
        let figures = NoiseFigures {
            bias_instability: 1.0,
            bias_correlation_s: 0.5,
            ..Default::default()
        };
        for dt in [0.001, 0.1, 2.0] {
            let mut rng = stream(2, "t");
            let mut axis = AxisNoise::new(figures, &mut rng);
            let n = 40_000;
            let var: f64 = (0..n)
                .map(|_| axis.step(dt, 0.0, &mut rng).powi(2))
                .sum::<f64>()
                / n as f64;
            let q = figures.markov_sigma();
            // Correlated samples: the estimate is loose at small steps.
            assert!(
                (var.sqrt() / q - 1.0).abs() < 0.1,
                "dt {dt}: {} vs {q}",
                var.sqrt()
            );
        }
    }

    #[test]
    fn the_temperature_coefficient_scales_the_temperature_offset() {
        let figures = NoiseFigures {
            temperature_coefficient_sigma: 1.0,
            ..Default::default()
        };
        let mut rng = stream(3, "t");
        let mut axis = AxisNoise::new(figures, &mut rng);
        let at_zero = axis.step(0.01, 0.0, &mut rng);
        let at_two = axis.step(0.01, 2.0, &mut rng);
        assert_eq!(at_zero, 0.0);
        assert!((at_two - 2.0 * axis.temperature_coefficient).abs() < 1e-15);
        assert!(at_two != 0.0);
    }
}

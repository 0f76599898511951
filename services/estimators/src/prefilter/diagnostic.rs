//! Diagnostic filter with a threshold, eq. 5.12 (L4797–4805).
//!
//! A sample is accepted when it is within ε of the value expected from the last *accepted*
//! samples; otherwise the output is filled by extrapolating the accepted ones: zero order (the
//! last accepted value, the printed `x̂_i = x_{i−1}`) or first order (`2x̂_{i−1} − x̂_{i−2}` along
//! the last accepted slope). The digest's note to L4797 ([INF], Fig. 5.16 is missing): comparing
//! with the raw previous sample, as the printed formula reads, lets the sample after a fault be
//! judged against the fault; comparing with the last accepted value removes faults of any length.
//!
//! Beyond the seed: a real step in the signal would otherwise be refused forever, so after
//! `reacquire_after` rejections in a row the filter accepts the new level.

use crate::rejected::Rejected;

/// How rejected samples are filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolation {
    /// Hold the last accepted value.
    #[default]
    ZeroOrder,
    /// Continue the slope of the last two accepted values.
    FirstOrder,
}

/// Settings of [`DiagnosticFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiagnosticSettings {
    /// ε: the largest plausible change between consecutive samples, in the channel's unit.
    pub threshold: f64,
    pub extrapolation: Extrapolation,
    /// Accept the sample after this many consecutive rejections (a genuine step); `None` never.
    pub reacquire_after: Option<u32>,
}

impl Default for DiagnosticSettings {
    fn default() -> Self {
        Self {
            threshold: 1.0,
            extrapolation: Extrapolation::ZeroOrder,
            reacquire_after: Some(50),
        }
    }
}

/// An accepted sample and its index in the stream.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Accepted {
    index: u64,
    value: f64,
}

#[derive(Debug, Clone)]
pub struct DiagnosticFilter {
    settings: DiagnosticSettings,
    last: Option<Accepted>,
    before_last: Option<Accepted>,
    index: u64,
    in_a_row: u32,
    rejected: u64,
}

impl DiagnosticFilter {
    pub fn new(settings: DiagnosticSettings) -> Self {
        Self {
            settings,
            last: None,
            before_last: None,
            index: 0,
            in_a_row: 0,
            rejected: 0,
        }
    }

    pub fn settings(&self) -> &DiagnosticSettings {
        &self.settings
    }

    /// Samples rejected (filled by extrapolation) or refused as non-finite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The value the accepted history predicts for the current index.
    fn expected(&self, last: Accepted) -> f64 {
        match (self.settings.extrapolation, self.before_last) {
            (Extrapolation::FirstOrder, Some(prev)) => {
                let slope = (last.value - prev.value) / (last.index - prev.index) as f64;
                last.value + slope * (self.index - last.index) as f64
            }
            _ => last.value,
        }
    }

    pub fn filter(&mut self, x: f64) -> Result<f64, Rejected> {
        if !x.is_finite() {
            self.rejected += 1;
            return Err(Rejected::NotFinite { what: "sample" });
        }
        let out = match self.last {
            None => self.accept(x),
            Some(last) => {
                let expected = self.expected(last);
                let reacquire = self
                    .settings
                    .reacquire_after
                    .is_some_and(|n| self.in_a_row >= n);
                // Written so that a NaN threshold rejects rather than accepts everything.
                if (x - expected).abs() <= self.settings.threshold || reacquire {
                    if reacquire {
                        // A new level: the accepted history says nothing about it.
                        self.last = None;
                    }
                    self.accept(x)
                } else {
                    self.in_a_row += 1;
                    self.rejected += 1;
                    expected
                }
            }
        };
        self.index += 1;
        Ok(out)
    }

    fn accept(&mut self, x: f64) -> f64 {
        self.before_last = self.last;
        self.last = Some(Accepted {
            index: self.index,
            value: x,
        });
        self.in_a_row = 0;
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(settings: DiagnosticSettings, x: &[f64]) -> (Vec<f64>, u64) {
        let mut f = DiagnosticFilter::new(settings);
        let out = x.iter().map(|&v| f.filter(v).unwrap()).collect();
        (out, f.rejected())
    }

    // Digest fusion-lns.md §7, T18: ε = 1. Comparing with the last accepted value gives
    // [0, 0.5, 0.5, 1.0, 1.2]; the raw comparison (the printed form) would give
    // [0, 0.5, 0.5, 0.5, 1.2], losing the good sample 1.0 after the fault.
    #[test]
    fn t18_compares_with_the_last_accepted_value() {
        let settings = DiagnosticSettings {
            threshold: 1.0,
            ..Default::default()
        };
        let (out, rejected) = run(settings, &[0.0, 0.5, 10.0, 1.0, 1.2]);
        assert_eq!(out, vec![0.0, 0.5, 0.5, 1.0, 1.2]);
        assert_eq!(rejected, 1);
    }

    #[test]
    fn faults_of_any_length_are_removed_and_clean_signals_pass_unchanged() {
        let settings = DiagnosticSettings {
            threshold: 0.3,
            reacquire_after: None,
            ..Default::default()
        };
        let clean: Vec<f64> = (0..40).map(|i| (i as f64 * 0.1).sin()).collect();
        assert_eq!(run(settings, &clean).0, clean);
        let mut faulty = clean.clone();
        for v in &mut faulty[10..25] {
            *v = 50.0;
        }
        let (out, rejected) = run(settings, &faulty);
        assert_eq!(rejected, 15);
        assert!(out[10..25].iter().all(|&v| v == clean[9]));
        assert_eq!(out[25..], clean[25..]);
    }

    #[test]
    fn first_order_fill_continues_the_slope() {
        // The second sample is judged by zero order (no slope yet), hence ε > 1.
        let settings = DiagnosticSettings {
            threshold: 1.5,
            extrapolation: Extrapolation::FirstOrder,
            reacquire_after: None,
        };
        let (out, rejected) = run(settings, &[0.0, 1.0, 2.0, 40.0, -40.0, 5.0, 6.0]);
        assert_eq!(out, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(rejected, 2);
    }

    #[test]
    fn a_genuine_step_is_reacquired() {
        let settings = DiagnosticSettings {
            threshold: 0.5,
            extrapolation: Extrapolation::FirstOrder,
            reacquire_after: Some(3),
        };
        let (out, rejected) = run(settings, &[0.0, 0.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.1]);
        assert_eq!(out, vec![0.0, 0.0, 0.0, 0.0, 0.0, 9.0, 9.0, 9.1]);
        assert_eq!(rejected, 3);
    }
}

//! Threshold-less diagnostic filter with k = 3 (L4809–4811).
//!
//! Over the last three samples, Δ1 = |x_{i−1} − x_{i−2}|, Δ2 = |x_i − x_{i−2}|,
//! Δ3 = |x_i − x_{i−1}|. A single fault inflates the two differences it takes part in, so the
//! smallest Δ is the pair of good samples; the output is their arithmetic mean and the third
//! sample is dropped (digest [INF]: numbering 1 = x_i, 2 = x_{i−1}, 3 = x_{i−2}). It needs no
//! threshold but, like the median, it smooths a fault-free signal too.

use crate::rejected::Rejected;

#[derive(Debug, Clone, Default)]
pub struct ClosestPair {
    /// x_{i−2}, x_{i−1}.
    history: [Option<f64>; 2],
    rejected: u64,
}

impl ClosestPair {
    pub fn new() -> Self {
        Self::default()
    }

    /// Samples dropped on arrival (the newest was the odd one out), plus non-finite ones.
    /// Every window drops one of its three samples; a sample counts when it is dropped as the
    /// newest, so a single spike counts once.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    pub fn filter(&mut self, x: f64) -> Result<f64, Rejected> {
        if !x.is_finite() {
            self.rejected += 1;
            return Err(Rejected::NotFinite { what: "sample" });
        }
        let out = match self.history {
            [Some(x2), Some(x1)] => {
                let (mean, dropped_newest) = closest_pair(x2, x1, x);
                if dropped_newest {
                    self.rejected += 1;
                }
                mean
            }
            // Fewer than three samples: nothing to compare with yet.
            _ => x,
        };
        self.history = [self.history[1], Some(x)];
        Ok(out)
    }
}

/// The mean of the closest two of (x_{i−2}, x_{i−1}, x_i), and whether x_i was the one dropped.
pub fn closest_pair(x2: f64, x1: f64, x0: f64) -> (f64, bool) {
    let d1 = (x1 - x2).abs();
    let d2 = (x0 - x2).abs();
    let d3 = (x0 - x1).abs();
    if d1 <= d2 && d1 <= d3 {
        // On a tie the newest is not the odd one out.
        (0.5 * (x1 + x2), d1 < d2 && d1 < d3)
    } else if d2 <= d3 {
        (0.5 * (x0 + x2), false)
    } else {
        (0.5 * (x0 + x1), false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Digest fusion-lns.md §7, T19: (1.0, 1.1, 9.0) → Δ = (0.1, 8.0, 7.9) → drop x_i, 1.05.
    #[test]
    fn t19_drops_the_odd_sample() {
        let (mean, dropped_newest) = closest_pair(1.0, 1.1, 9.0);
        assert!((mean - 1.05).abs() < 1e-12);
        assert!(dropped_newest);
        assert_eq!(closest_pair(1.0, 9.0, 1.2).0, 1.1);
        assert_eq!(closest_pair(9.0, 1.0, 1.2).0, 1.1);
    }

    #[test]
    fn a_single_spike_never_reaches_the_output() {
        let mut f = ClosestPair::new();
        let x = [1.0, 1.0, 1.0, 30.0, 1.0, 1.0, 1.0];
        let out: Vec<f64> = x.iter().map(|&v| f.filter(v).unwrap()).collect();
        assert!(out.iter().all(|&v| v == 1.0), "{out:?}");
        assert_eq!(f.rejected(), 1);
    }
}

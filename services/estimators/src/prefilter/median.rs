//! Moving median, eq. 5.11 (L4780–4787): a window of k = 2n+1 samples is insensitive to n faults.
//!
//! The printed form is centred, `x̂_i = med(x_{i+1}, x_i, x_{i−1})`; a filter that runs live can
//! only be causal, so [`MovingMedian`] outputs the median of the last k samples, which is the
//! centred estimate of the sample n steps back (n samples of delay). Until the window has filled
//! (the text gives no endpoint rule, L4787 is out of range at its ends) the median of the samples
//! seen so far is used; with an even count, the mean of the two middle ones.

use std::collections::VecDeque;

use crate::rejected::Rejected;

/// Causal moving median over the last `2·faults + 1` samples.
#[derive(Debug, Clone)]
pub struct MovingMedian {
    window: usize,
    /// Samples in the window and whether each has appeared at the output yet.
    samples: VecDeque<(f64, bool)>,
    sorted: Vec<f64>,
    rejected: u64,
}

impl MovingMedian {
    /// A median that removes up to `faults` consecutive faults (window 2·faults + 1).
    pub fn new(faults: usize) -> Self {
        let window = 2 * faults + 1;
        Self {
            window,
            samples: VecDeque::with_capacity(window),
            sorted: Vec::with_capacity(window),
            rejected: 0,
        }
    }

    pub fn window(&self) -> usize {
        self.window
    }

    /// Samples that left the window without their value ever reaching the output (the median
    /// replaced them), plus refused non-finite samples.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    pub fn filter(&mut self, x: f64) -> Result<f64, Rejected> {
        if !x.is_finite() {
            self.rejected += 1;
            return Err(Rejected::NotFinite { what: "sample" });
        }
        if self.samples.len() == self.window {
            if let Some((_, passed)) = self.samples.pop_front() {
                if !passed {
                    self.rejected += 1;
                }
            }
        }
        self.samples.push_back((x, false));
        self.sorted.clear();
        self.sorted.extend(self.samples.iter().map(|(v, _)| *v));
        // total_cmp: every value here is finite, so this is the numeric order.
        self.sorted.sort_by(f64::total_cmp);
        let n = self.sorted.len();
        let median = if n % 2 == 1 {
            self.sorted[n / 2]
        } else {
            0.5 * (self.sorted[n / 2 - 1] + self.sorted[n / 2])
        };
        for (value, passed) in &mut self.samples {
            if *value == median {
                *passed = true;
            }
        }
        Ok(median)
    }
}

/// The centred median of eq. 5.11 over a whole record: element i is the median of
/// `x[i−n ..= i+n]`, for the interior i = n … len−n−1 only (the text defines no endpoints).
pub fn centred_median(x: &[f64], faults: usize) -> Vec<f64> {
    let k = 2 * faults + 1;
    x.windows(k)
        .map(|w| {
            let mut w = w.to_vec();
            w.sort_by(f64::total_cmp);
            w[faults]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    // Digest fusion-lns.md §7, T17.
    #[test]
    fn t17_single_spike_removed_by_k3() {
        assert_eq!(
            centred_median(&[0.0, 0.0, 5.0, 0.0, 0.0], 1),
            vec![0.0, 0.0, 0.0]
        );
    }

    #[test]
    fn t17_ramp_and_step_are_root_signals() {
        let ramp: Vec<f64> = (0..8).map(|i| i as f64 * 0.5).collect();
        assert_eq!(centred_median(&ramp, 1), ramp[1..7].to_vec());
        assert_eq!(centred_median(&ramp, 2), ramp[2..6].to_vec());
        let step = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        assert_eq!(centred_median(&step, 1), step[1..5].to_vec());
    }

    #[test]
    fn t17_two_sample_pulse_passes_k3_and_is_removed_by_k5() {
        let pulse = [0.0, 0.0, 5.0, 5.0, 0.0, 0.0];
        assert_eq!(centred_median(&pulse, 1), vec![0.0, 5.0, 5.0, 0.0]);
        assert_eq!(centred_median(&pulse, 2), vec![0.0, 0.0]);
    }

    #[test]
    fn causal_median_is_the_centred_one_delayed_and_counts_replaced_samples() {
        let x = [0.0, 0.0, 5.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let mut f = MovingMedian::new(1);
        let out: Vec<f64> = x.iter().map(|&v| f.filter(v).unwrap()).collect();
        // Once the window is full, output i is the centred median at i − 1.
        assert_eq!(&out[2..], centred_median(&x, 1).as_slice());
        // The spike never reached the output; everything else did.
        assert_eq!(f.rejected(), 1);
    }

    #[test]
    fn k5_removes_two_consecutive_faults_live() {
        let mut f = MovingMedian::new(2);
        let x = [1.0, 1.0, 1.0, 90.0, -90.0, 1.0, 1.0, 1.0];
        for &v in &x {
            assert_eq!(f.filter(v).unwrap(), 1.0);
        }
    }
}

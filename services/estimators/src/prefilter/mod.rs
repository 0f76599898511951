//! Guaranteed pre-filters of dissertation §5.2 (digest fusion-lns.md §4): they sit in front of
//! every estimator input and remove gross faults (spikes, dropouts read as huge values) before a
//! Kalman filter sees them.
//!
//! * [`MovingMedian`]: window k = 2n+1 removes up to n consecutive faults (eq. 5.11).
//! * [`DiagnosticFilter`]: a threshold on the step from the last *accepted* value, with zero- or
//!   first-order fill (eq. 5.12); removes faults of any length.
//! * [`ClosestPair`]: the threshold-less diagnostic filter with k = 3 (L4809–4811).
//!
//! Each works on one scalar channel and counts the samples it rejected; [`Prefilter`] picks one
//! by its [`PrefilterSettings`], and [`AxisPrefilter`] runs one per axis of a 3-vector channel.

mod closest_pair;
mod diagnostic;
mod median;

pub use closest_pair::ClosestPair;
pub use diagnostic::{DiagnosticFilter, DiagnosticSettings, Extrapolation};
pub use median::{centred_median, MovingMedian};

use nalgebra::Vector3;

use crate::rejected::Rejected;

/// Which pre-filter a channel runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PrefilterSettings {
    /// Pass samples through (only non-finite ones are refused).
    #[default]
    None,
    /// Moving median rejecting up to `faults` consecutive faults: window 2·faults + 1.
    Median { faults: usize },
    /// Diagnostic filter with a threshold.
    Diagnostic(DiagnosticSettings),
    /// Threshold-less diagnostic filter, k = 3.
    ClosestPair,
}

/// One scalar channel's pre-filter.
#[derive(Debug, Clone)]
pub enum Prefilter {
    None { rejected: u64 },
    Median(MovingMedian),
    Diagnostic(DiagnosticFilter),
    ClosestPair(ClosestPair),
}

impl Prefilter {
    pub fn new(settings: PrefilterSettings) -> Self {
        match settings {
            PrefilterSettings::None => Prefilter::None { rejected: 0 },
            PrefilterSettings::Median { faults } => Prefilter::Median(MovingMedian::new(faults)),
            PrefilterSettings::Diagnostic(s) => Prefilter::Diagnostic(DiagnosticFilter::new(s)),
            PrefilterSettings::ClosestPair => Prefilter::ClosestPair(ClosestPair::new()),
        }
    }

    /// Filters one sample. A non-finite sample is refused (and counted) without touching the
    /// filter's history.
    pub fn filter(&mut self, x: f64) -> Result<f64, Rejected> {
        match self {
            Prefilter::None { rejected } => {
                if x.is_finite() {
                    Ok(x)
                } else {
                    *rejected += 1;
                    Err(Rejected::NotFinite { what: "sample" })
                }
            }
            Prefilter::Median(f) => f.filter(x),
            Prefilter::Diagnostic(f) => f.filter(x),
            Prefilter::ClosestPair(f) => f.filter(x),
        }
    }

    /// Samples this filter rejected or replaced so far (including non-finite ones).
    pub fn rejected(&self) -> u64 {
        match self {
            Prefilter::None { rejected } => *rejected,
            Prefilter::Median(f) => f.rejected(),
            Prefilter::Diagnostic(f) => f.rejected(),
            Prefilter::ClosestPair(f) => f.rejected(),
        }
    }
}

/// The same pre-filter on each axis of a 3-vector channel (accelerometer, gyro, magnetometer).
#[derive(Debug, Clone)]
pub struct AxisPrefilter {
    axes: [Prefilter; 3],
}

impl AxisPrefilter {
    pub fn new(settings: PrefilterSettings) -> Self {
        Self {
            axes: std::array::from_fn(|_| Prefilter::new(settings)),
        }
    }

    /// Filters a vector sample. A vector with any non-finite component is refused whole, so no
    /// axis' history moves ahead of the others.
    pub fn filter(&mut self, v: &Vector3<f64>) -> Result<Vector3<f64>, Rejected> {
        if !v.iter().all(|x| x.is_finite()) {
            for axis in &mut self.axes {
                // Counted on every axis: the whole vector was lost.
                let _ = axis.filter(f64::NAN);
            }
            return Err(Rejected::NotFinite {
                what: "vector sample",
            });
        }
        let mut out = Vector3::zeros();
        for (i, axis) in self.axes.iter_mut().enumerate() {
            out[i] = axis.filter(v[i])?;
        }
        Ok(out)
    }

    /// Rejected samples per axis.
    pub fn rejected(&self) -> [u64; 3] {
        std::array::from_fn(|i| self.axes[i].rejected())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_refuses_non_finite_samples_and_counts_them() {
        for settings in [
            PrefilterSettings::None,
            PrefilterSettings::Median { faults: 1 },
            PrefilterSettings::Diagnostic(DiagnosticSettings::default()),
            PrefilterSettings::ClosestPair,
        ] {
            let mut f = Prefilter::new(settings);
            assert_eq!(f.filter(1.0), Ok(1.0), "{settings:?}");
            assert!(f.filter(f64::NAN).is_err());
            assert!(f.filter(f64::INFINITY).is_err());
            assert_eq!(f.rejected(), 2, "{settings:?}");
            // The history is untouched: the next good sample is treated as if the bad ones
            // never came.
            assert_eq!(f.filter(1.0), Ok(1.0), "{settings:?}");
        }
    }

    #[test]
    fn axis_prefilter_refuses_a_partly_bad_vector_whole() {
        let mut f = AxisPrefilter::new(PrefilterSettings::Median { faults: 1 });
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(f.filter(&v), Ok(v));
        assert!(f.filter(&Vector3::new(1.0, f64::NAN, 3.0)).is_err());
        assert_eq!(f.rejected(), [1, 1, 1]);
    }
}

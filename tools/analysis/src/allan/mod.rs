//! Allan deviation (digest errors-allan.md §2) and the noise fit of eq. 3.81 (§2, §4).

pub mod fit;
pub mod grid;
pub mod nonoverlapping;
pub mod overlapping;

pub use fit::{fit, read_offs, AllanFit, FitTerms, ReadOffs};
pub use nonoverlapping::NonOverlapping;
pub use overlapping::Overlapping;

/// The deviation at one cluster time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllanPoint {
    /// Cluster length in samples.
    pub m: u64,
    pub tau_s: f64,
    pub adev: f64,
    /// Number of squared differences averaged.
    pub terms: u64,
    /// Roughly independent differences among them (weights of the fit): overlapping differences
    /// of one cluster time share samples, so about terms/m of them are independent.
    pub independent: f64,
}

/// Either estimator, fed one sample at a time.
pub enum Estimator {
    Overlapping(Overlapping),
    NonOverlapping(NonOverlapping),
}

impl Estimator {
    /// `points_per_decade` log-spaced cluster lengths.
    pub fn new(overlapping: bool, tau0_s: f64, points_per_decade: u32) -> Self {
        if overlapping {
            Self::Overlapping(Overlapping::new(
                tau0_s,
                points_per_decade,
                overlapping::DEFAULT_LEVEL_CAPACITY,
            ))
        } else {
            Self::NonOverlapping(NonOverlapping::new(tau0_s, points_per_decade))
        }
    }

    pub fn push(&mut self, y: f64) {
        match self {
            Self::Overlapping(e) => e.push(y),
            Self::NonOverlapping(e) => e.push(y),
        }
    }

    pub fn samples(&self) -> u64 {
        match self {
            Self::Overlapping(e) => e.samples(),
            Self::NonOverlapping(e) => e.samples(),
        }
    }

    /// The deviations, for cluster times up to the estimator's stop ratio.
    pub fn finish(self) -> Vec<AllanPoint> {
        match self {
            Self::Overlapping(e) => e.finish(),
            Self::NonOverlapping(e) => e.finish(),
        }
    }
}

/// Removes a constant from the samples before they are summed: the deviation does not change,
/// and the running sums stay small, so no precision is lost on a large mean (allantools
/// subtracts the mean for the same reason; a stream uses its first block's mean instead).
#[derive(Debug, Clone)]
pub(crate) struct Centering {
    pending: Vec<f64>,
    offset: Option<f64>,
}

/// Samples whose mean becomes the offset.
const CENTERING_BLOCK: usize = 4096;

impl Centering {
    pub(crate) fn new() -> Self {
        Self {
            pending: Vec::new(),
            offset: None,
        }
    }

    /// Passes centred samples to `sink`, holding back at most the first block.
    pub(crate) fn push(&mut self, y: f64, mut sink: impl FnMut(f64)) {
        match self.offset {
            Some(offset) => sink(y - offset),
            None => {
                self.pending.push(y);
                if self.pending.len() == CENTERING_BLOCK {
                    self.flush(sink);
                }
            }
        }
    }

    /// Samples held back until the offset is known.
    pub(crate) fn held(&self) -> u64 {
        self.pending.len() as u64
    }

    /// Releases what is held back (at the end of a short input).
    pub(crate) fn flush(&mut self, mut sink: impl FnMut(f64)) {
        if self.offset.is_none() {
            let n = self.pending.len().max(1) as f64;
            let offset = self.pending.iter().sum::<f64>() / n;
            self.offset = Some(offset);
            for y in std::mem::take(&mut self.pending) {
                sink(y - offset);
            }
        }
    }
}

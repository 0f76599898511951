//! The overlapping Allan deviation (eq. 3.82 with the phase as the cumulative sum, as in
//! NIST SP 1065 and allantools' `oadev`), computed while the samples stream by.
//!
//! σ²(mτ0) = Σ_i (x_{i+2m} − 2x_{i+m} + x_i)² / (2 (mτ0)² (N_x − 2m)), x_0 = 0, x_n = τ0·Σ_{k<n} y_k.
//!
//! Memory bound. A term of cluster length m needs the phase 2m samples back, so an exact
//! streaming estimator keeps the last 2m phase values. Level 0 keeps `capacity` values (a ring
//! buffer, 8 MiB by default) and computes every cluster length with 2m < capacity exactly, over
//! all N − 2m overlapping differences: that is every m up to 524 287 samples (87 min at 100 Hz).
//! Level L keeps the same number of values of every 2^L-th phase point and serves the longer
//! cluster lengths (rounded to multiples of 2^L) from differences starting at every 2^L-th
//! sample: still an unbiased Allan variance, with a little less averaging than the fully
//! overlapping one. A level is opened when the one below fills, from every other value of its
//! buffer, so the memory is capacity × 8 bytes × (1 + log2(N/capacity)): 64 MiB for 100 million
//! samples, whatever the file size, and a handful of values per cluster length besides.

use super::grid::LogGrid;
use super::{AllanPoint, Centering};

/// Phase values per level (a power of two).
pub const DEFAULT_LEVEL_CAPACITY: usize = 1 << 20;

/// Largest reported cluster length: m ≤ N/4 (the stop ratio Stable32 uses for the overlapping
/// deviation: beyond it there are too few independent differences to mean anything).
const STOP_RATIO: u64 = 4;

#[derive(Debug, Clone)]
struct Cluster {
    /// Cluster length in phase points of this level.
    m: usize,
    sum: f64,
    terms: u64,
}

#[derive(Debug, Clone)]
struct Level {
    /// Phase points between stored values (2^level).
    stride: u64,
    /// Ring buffer of the last `capacity` stored phase values.
    phase: Vec<f64>,
    /// Stored values so far.
    stored: u64,
    clusters: Vec<Cluster>,
}

impl Level {
    fn store(&mut self, x: f64) {
        let mask = self.phase.len() - 1;
        let j = self.stored as usize;
        self.phase[j & mask] = x;
        for cluster in &mut self.clusters {
            let m = cluster.m;
            if j >= 2 * m {
                let d = x - 2.0 * self.phase[(j - m) & mask] + self.phase[(j - 2 * m) & mask];
                cluster.sum += d * d;
                cluster.terms += 1;
            }
        }
        self.stored += 1;
    }
}

/// Streaming overlapping Allan deviation over log-spaced cluster times.
#[derive(Debug, Clone)]
pub struct Overlapping {
    tau0_s: f64,
    capacity: usize,
    grid: LogGrid,
    /// The next grid length not yet given to a level.
    next_m: u64,
    levels: Vec<Level>,
    centering: Centering,
    /// Phase (in units of the samples times τ0/τ0: the τ0 factor cancels in the ratio).
    x: f64,
    /// Phase points so far (samples + 1).
    points: u64,
}

impl Overlapping {
    /// `capacity`: phase values per level, rounded up to a power of two (at least 8).
    pub fn new(tau0_s: f64, per_decade: u32, capacity: usize) -> Self {
        let capacity = capacity.max(8).next_power_of_two();
        let mut grid = LogGrid::new(per_decade);
        let next_m = grid.next().unwrap_or(1);
        let mut estimator = Self {
            tau0_s,
            capacity,
            grid,
            next_m,
            levels: Vec::new(),
            centering: Centering::new(),
            x: 0.0,
            points: 0,
        };
        estimator.open_level();
        estimator.store(0.0);
        estimator
    }

    /// Samples pushed so far.
    pub fn samples(&self) -> u64 {
        self.points.saturating_sub(1) + self.pending()
    }

    fn pending(&self) -> u64 {
        self.centering.held()
    }

    pub fn push(&mut self, y: f64) {
        let mut centering = std::mem::replace(&mut self.centering, Centering::new());
        centering.push(y, |v| self.integrate(v));
        self.centering = centering;
    }

    fn integrate(&mut self, y: f64) {
        self.x += y;
        let x = self.x;
        self.store(x);
    }

    /// Stores phase point number `self.points` in every level whose stride divides it.
    fn store(&mut self, x: f64) {
        let n = self.points;
        let mut level = 0;
        while level < self.levels.len() {
            // Strides are powers of two.
            if n & (self.levels[level].stride - 1) != 0 {
                break;
            }
            self.levels[level].store(x);
            if level + 1 == self.levels.len() && self.levels[level].stored == self.capacity as u64 {
                self.open_level();
            }
            level += 1;
        }
        self.points += 1;
    }

    /// Opens the next level: stride twice the last one, seeded with every other value of the
    /// last (which is full and still holds everything from phase point 0).
    fn open_level(&mut self) {
        let index = self.levels.len() as u32;
        let stride = 1u64 << index;
        let capacity = self.capacity;
        let mut phase = vec![0.0; capacity];
        let mut stored = 0;
        if let Some(below) = self.levels.last() {
            for (j, value) in below.phase.iter().step_by(2).enumerate() {
                phase[j] = *value;
            }
            stored = (capacity / 2) as u64;
        }
        // This level takes the grid lengths that fit its buffer (2m' < capacity in its units).
        let mut clusters: Vec<Cluster> = Vec::new();
        while 2 * ((self.next_m + stride / 2) / stride) < capacity as u64 {
            let m = ((self.next_m + stride / 2) / stride) as usize;
            if clusters.last().map(|c| c.m) != Some(m) {
                clusters.push(Cluster {
                    m,
                    sum: 0.0,
                    terms: 0,
                });
            }
            self.next_m = self.grid.next().unwrap_or(u64::MAX);
        }
        self.levels.push(Level {
            stride,
            phase,
            stored,
            clusters,
        });
    }

    /// The deviations for m ≤ N/4.
    pub fn finish(mut self) -> Vec<AllanPoint> {
        let mut centering = std::mem::replace(&mut self.centering, Centering::new());
        centering.flush(|v| self.integrate(v));
        let samples = self.points.saturating_sub(1);
        let mut out: Vec<AllanPoint> = Vec::new();
        for level in &self.levels {
            for cluster in &level.clusters {
                let m = cluster.m as u64 * level.stride;
                if cluster.terms == 0 || m * STOP_RATIO > samples {
                    continue;
                }
                if out.last().is_some_and(|p| p.m >= m) {
                    continue;
                }
                let variance = cluster.sum / (2.0 * cluster.terms as f64);
                out.push(AllanPoint {
                    m,
                    tau_s: m as f64 * self.tau0_s,
                    adev: variance.sqrt() / m as f64,
                    terms: cluster.terms,
                    independent: (cluster.terms as f64 * level.stride as f64 / m as f64).max(1.0),
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain formula over a whole array.
    fn direct(y: &[f64], m: usize) -> f64 {
        let mut x = vec![0.0];
        for v in y {
            x.push(x.last().unwrap() + v);
        }
        let n = x.len() - 2 * m;
        let s: f64 = (0..n)
            .map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2))
            .sum();
        (s / (2.0 * n as f64)).sqrt() / m as f64
    }

    fn noise(n: usize) -> Vec<f64> {
        // A fixed linear congruential sequence: enough for a deterministic check.
        let mut state = 12345u64;
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5 + 100.0
            })
            .collect()
    }

    #[test]
    fn level_zero_is_exact() {
        let y = noise(5000);
        let mut estimator = Overlapping::new(0.01, 10, 1 << 12);
        for v in &y {
            estimator.push(*v);
        }
        let points = estimator.finish();
        assert!(points.iter().any(|p| p.m == 1000));
        for p in &points {
            let want = direct(&y, p.m as usize);
            assert!(
                ((p.adev - want) / want).abs() < 1e-9,
                "m {}: {} vs {want}",
                p.m,
                p.adev
            );
            assert!((p.tau_s - p.m as f64 * 0.01).abs() < 1e-12);
        }
    }

    #[test]
    fn upper_levels_stay_close_and_bounded() {
        // A tiny capacity forces five levels on 20 000 samples.
        let y = noise(20000);
        let mut estimator = Overlapping::new(1.0, 10, 64);
        for v in &y {
            estimator.push(*v);
        }
        assert!(estimator.levels.len() >= 5);
        assert!(estimator.levels.iter().all(|l| l.phase.len() == 64));
        let points = estimator.finish();
        let last = points.last().unwrap();
        assert!(last.m * 4 <= 20000 && last.m > 1000, "{last:?}");
        for p in &points {
            let want = direct(&y, p.m as usize);
            // Sub-sampled differences: same expectation, a little more scatter.
            assert!(
                ((p.adev - want) / want).abs() < 0.35,
                "m {}: {} vs {want}",
                p.m,
                p.adev
            );
            if p.m < 32 {
                assert!(((p.adev - want) / want).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn white_noise_slope() {
        let y = noise(100_000);
        let mut estimator = Overlapping::new(1.0, 5, 1 << 16);
        for v in &y {
            estimator.push(*v);
        }
        let points = estimator.finish();
        // Uniform noise on [−0.5, 0.5]: σ = 1/√12, σ_A(τ) = σ/√τ.
        let sigma = 1.0 / 12f64.sqrt();
        for p in points.iter().filter(|p| p.m <= 100) {
            let want = sigma / (p.tau_s).sqrt();
            assert!(
                ((p.adev - want) / want).abs() < 0.1,
                "m {}: {} vs {want}",
                p.m,
                p.adev
            );
        }
    }
}

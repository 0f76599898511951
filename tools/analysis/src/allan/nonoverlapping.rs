//! The seed's non-overlapping Allan deviation (appendix Ф `allan.m`, eq. §3.2.1): K = ⌊N/M⌋
//! cluster means ȳ_k, σ² = Σ(ȳ_{k+1} − ȳ_k)²/(2(K − 1)). Each cluster length needs only its
//! running cluster sum and the previous mean, so any length of input streams in constant memory.

use super::grid::LogGrid;
use super::{AllanPoint, Centering};

/// Largest reported cluster length: M ≤ N/2, the seed's limit (K ≥ 2 clusters).
const STOP_RATIO: u64 = 2;

#[derive(Debug, Clone)]
struct Cluster {
    m: u64,
    sum: f64,
    filled: u64,
    previous: Option<f64>,
    squares: f64,
    differences: u64,
}

/// Streaming non-overlapping deviation; cluster lengths are added while the input grows, so a
/// stream needs no length up front.
#[derive(Debug, Clone)]
pub struct NonOverlapping {
    tau0_s: f64,
    grid: LogGrid,
    next_m: u64,
    clusters: Vec<Cluster>,
    centering: Centering,
    samples: u64,
    /// Sum of all (centred) samples so far.
    total: f64,
}

impl NonOverlapping {
    pub fn new(tau0_s: f64, per_decade: u32) -> Self {
        let mut grid = LogGrid::new(per_decade);
        let next_m = grid.next().unwrap_or(1);
        Self {
            tau0_s,
            grid,
            next_m,
            clusters: Vec::new(),
            centering: Centering::new(),
            samples: 0,
            total: 0.0,
        }
    }

    pub fn samples(&self) -> u64 {
        self.samples + self.centering.held()
    }

    pub fn push(&mut self, y: f64) {
        let mut centering = std::mem::replace(&mut self.centering, Centering::new());
        centering.push(y, |v| self.accumulate(v));
        self.centering = centering;
    }

    fn accumulate(&mut self, y: f64) {
        // A cluster length is opened just before its first cluster completes. Until then every
        // sample so far belongs to that first cluster, so it starts from the running total and
        // is exactly as if it had been there from sample 0.
        while self.next_m <= self.samples + 1 {
            self.open();
        }
        for cluster in &mut self.clusters {
            cluster.sum += y;
            cluster.filled += 1;
            if cluster.filled == cluster.m {
                let mean = cluster.sum / cluster.m as f64;
                if let Some(previous) = cluster.previous {
                    cluster.squares += (mean - previous).powi(2);
                    cluster.differences += 1;
                }
                cluster.previous = Some(mean);
                cluster.sum = 0.0;
                cluster.filled = 0;
            }
        }
        self.total += y;
        self.samples += 1;
    }

    fn open(&mut self) {
        self.clusters.push(Cluster {
            m: self.next_m,
            sum: self.total,
            filled: self.samples,
            previous: None,
            squares: 0.0,
            differences: 0,
        });
        self.next_m = self.grid.next().unwrap_or(u64::MAX);
    }

    pub fn finish(mut self) -> Vec<AllanPoint> {
        let mut centering = std::mem::replace(&mut self.centering, Centering::new());
        centering.flush(|v| self.accumulate(v));
        let samples = self.samples;
        self.clusters
            .iter()
            .filter(|c| c.differences > 0 && c.m * STOP_RATIO <= samples)
            .map(|c| AllanPoint {
                m: c.m,
                tau_s: c.m as f64 * self.tau0_s,
                adev: (c.squares / (2.0 * c.differences as f64)).sqrt(),
                terms: c.differences,
                independent: c.differences as f64,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_seed_formula() {
        let y: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 101) as f64 + 5.0).collect();
        let mut estimator = NonOverlapping::new(0.0144242327109544, 10);
        for v in &y {
            estimator.push(*v);
        }
        let points = estimator.finish();
        // The grid has 398 and 501: 501 would leave a single cluster.
        assert_eq!(points.last().unwrap().m, 398);
        for p in &points {
            let m = p.m as usize;
            let k = y.len() / m;
            let means: Vec<f64> = (0..k)
                .map(|j| y[j * m..(j + 1) * m].iter().sum::<f64>() / m as f64)
                .collect();
            let s: f64 = means.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
            let want = (s / (2.0 * (k - 1) as f64)).sqrt();
            assert!(
                ((p.adev - want) / want).abs() < 1e-9,
                "m {m}: {} vs {want}",
                p.adev
            );
            assert_eq!(p.terms as usize, k - 1);
        }
    }
}

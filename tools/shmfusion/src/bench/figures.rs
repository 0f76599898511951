//! Histograms as the report shows them.

use hdrhistogram::Histogram;
use serde_json::{json, Value};

/// The quantiles every latency figure is given at.
pub struct Quantiles {
    pub p50: u64,
    pub p99: u64,
    pub p999: u64,
    pub max: u64,
    pub count: u64,
}

impl Quantiles {
    pub fn of(h: &Histogram<u64>) -> Self {
        let at = |q| {
            if h.is_empty() {
                0
            } else {
                h.value_at_quantile(q)
            }
        };
        Self {
            p50: at(0.5),
            p99: at(0.99),
            p999: at(0.999),
            max: if h.is_empty() { 0 } else { h.max() },
            count: h.len(),
        }
    }

    /// `{"p50":…,"p99":…,"p999":…,"max":…,"count":…}`.
    pub fn json(&self) -> Value {
        json!({
            "p50": self.p50,
            "p99": self.p99,
            "p999": self.p999,
            "max": self.max,
            "count": self.count,
        })
    }

    /// The same with `_ns` names, as a hop entry carries them.
    pub fn json_ns(&self) -> serde_json::Map<String, Value> {
        let mut m = serde_json::Map::new();
        m.insert("p50_ns".into(), self.p50.into());
        m.insert("p99_ns".into(), self.p99.into());
        m.insert("p999_ns".into(), self.p999.into());
        m.insert("max_ns".into(), self.max.into());
        m.insert("count".into(), self.count.into());
        m
    }
}

/// The sum of several histograms.
pub fn merged<'a>(histograms: impl IntoIterator<Item = &'a Histogram<u64>>) -> Histogram<u64> {
    let mut sum = shmfusion_runtime::bench::histogram();
    for h in histograms {
        // Same bounds everywhere (bench::histogram), so adding cannot fail; clamp if it does.
        if sum.add(h).is_err() {
            for v in h.iter_recorded() {
                sum.saturating_record_n(v.value_iterated_to(), v.count_at_value());
            }
        }
    }
    sum
}

/// A ratio for the report, `None` when the reference is empty.
pub fn ratio(value: u64, reference: u64) -> Option<f64> {
    (reference > 0).then(|| (value as f64 / reference as f64 * 100.0).round() / 100.0)
}

/// Nanoseconds as people read them: `850 ns`, `12.3 µs`, `4.56 ms`.
pub fn human_ns(ns: u64) -> String {
    match ns {
        0..=9_999 => format!("{ns} ns"),
        10_000..=9_999_999 => format!("{:.1} µs", ns as f64 / 1e3),
        _ => format!("{:.2} ms", ns as f64 / 1e6),
    }
}

/// The cumulative distribution of `h`: (value ns, fraction at or below it) at every recorded value.
pub fn cdf(h: &Histogram<u64>) -> Vec<(u64, f64)> {
    let total = h.len().max(1) as f64;
    let mut seen = 0u64;
    h.iter_recorded()
        .map(|v| {
            seen += v.count_at_value();
            (
                h.highest_equivalent(v.value_iterated_to()),
                seen as f64 / total,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_merges_and_cdf() {
        let mut a = shmfusion_runtime::bench::histogram();
        let mut b = shmfusion_runtime::bench::histogram();
        for v in 1..=100u64 {
            a.record(v * 1_000).unwrap();
        }
        b.record(1_000_000).unwrap();
        let m = merged([&a, &b]);
        let q = Quantiles::of(&m);
        assert_eq!(q.count, 101);
        assert!((50_000..=51_100).contains(&q.p50), "{}", q.p50);
        assert!(q.max >= 1_000_000);
        let c = cdf(&m);
        assert_eq!(c.last().unwrap().1, 1.0);
        assert!(c.windows(2).all(|w| w[0].0 <= w[1].0 && w[0].1 <= w[1].1));
        assert_eq!(Quantiles::of(&shmfusion_runtime::bench::histogram()).p99, 0);
        assert_eq!(ratio(150, 100), Some(1.5));
        assert_eq!(ratio(1, 0), None);
        assert_eq!(human_ns(12_345), "12.3 µs");
    }
}

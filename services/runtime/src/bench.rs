//! Measurements for `shmfusion bench`, recorded only when a process is started with
//! `--bench-out DIR`: a normal run creates no histogram and takes no extra clock reading.
//!
//! A process records named series of nanosecond values into HDR histograms ([`Series`]); every
//! subscriber records its hop latency (receive time minus the header's publish time) this way.
//! A series hands its histogram to this process's registry when it is dropped, and at exit
//! [`write`] stores the registry as `DIR/{process}.json`: each series with its labels and its
//! histogram in hdrhistogram's V2 + deflate encoding (base64), plus plain values such as tick
//! counts. `shmfusion bench` reads the files back with [`read_dir`]. One file format and one
//! code path serve every process, the pipeline's and the benchmark's own.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use base64::Engine;
use hdrhistogram::serialization::{Deserializer, Serializer, V2DeflateSerializer};
use hdrhistogram::Histogram;
use serde_json::{Map, Value};

/// Largest value a histogram holds: one minute. Larger ones are clamped to it.
const MAX_VALUE_NS: u64 = 60_000_000_000;
/// Significant decimal digits of every histogram (0.1 % resolution).
const SIGNIFICANT_DIGITS: u8 = 3;

/// A histogram of nanoseconds with the bounds every series uses.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_VALUE_NS, SIGNIFICANT_DIGITS)
        .expect("constant bounds are valid")
}

struct Registry {
    dir: PathBuf,
    process: String,
    series: Vec<(Map<String, Value>, Histogram<u64>)>,
    values: Map<String, Value>,
}

static REGISTRY: Mutex<Option<Registry>> = Mutex::new(None);

fn with_registry<R>(f: impl FnOnce(&mut Option<Registry>) -> R) -> R {
    // A panic while holding the lock leaves plain data behind; keep using it.
    let mut guard = REGISTRY.lock().unwrap_or_else(|p| p.into_inner());
    f(&mut guard)
}

/// Turns recording on for this process, which is called `process`; [`write`] puts its file in
/// `dir`. Call before creating any subscriber or series.
pub fn enable(dir: &Path, process: &str) {
    with_registry(|r| {
        *r = Some(Registry {
            dir: dir.to_path_buf(),
            process: process.to_string(),
            series: Vec::new(),
            values: Map::new(),
        })
    });
}

/// Whether this process records.
pub fn enabled() -> bool {
    with_registry(|r| r.is_some())
}

/// Stores a plain value (a count, a flag) under `key` in this process's file.
pub fn value(key: &str, value: Value) {
    with_registry(|r| {
        if let Some(r) = r {
            r.values.insert(key.to_string(), value);
        }
    });
}

/// One named series of nanosecond values. Inert (no histogram, no cost beyond a branch) when
/// recording is off.
pub struct Series {
    labels: Map<String, Value>,
    histogram: Option<Histogram<u64>>,
}

impl Series {
    /// A series called `name` (`hop`, `tick_jitter`, ...).
    pub fn new(name: &str) -> Self {
        let mut labels = Map::new();
        labels.insert("name".to_string(), Value::from(name));
        Self {
            labels,
            histogram: enabled().then(histogram),
        }
    }

    /// Adds a label (`from`, `to`, ...) that the report shows beside the figures.
    pub fn label(mut self, key: &str, value: impl Into<Value>) -> Self {
        self.set_label(key, value);
        self
    }

    pub fn set_label(&mut self, key: &str, value: impl Into<Value>) {
        self.labels.insert(key.to_string(), value.into());
    }

    /// Whether values are kept (so callers can skip computing them).
    pub fn is_on(&self) -> bool {
        self.histogram.is_some()
    }

    /// Records one value, clamped to the histogram's range.
    pub fn record(&mut self, value_ns: u64) {
        if let Some(h) = &mut self.histogram {
            h.saturating_record(value_ns.max(1));
        }
    }
}

impl Drop for Series {
    fn drop(&mut self) {
        if let Some(histogram) = self.histogram.take() {
            let labels = std::mem::take(&mut self.labels);
            with_registry(|r| {
                if let Some(r) = r {
                    r.series.push((labels, histogram));
                }
            });
        }
    }
}

/// The ages of results made from a source's samples (IMU sample → fused state, → command) as
/// a [`Series`], without the results made after the source's last sample. When a pipeline
/// stops, its drivers stop first and the daemons go on publishing from the last sample, which
/// ages by a loop period every tick for as long as the stop takes (up to 25 ms at 200 Hz, the
/// whole p99.9 of a 10 s run): that is the pipeline stopping, not its latency. So a result
/// that reuses a sample already seen is held until a newer sample shows that the source was
/// still publishing (then it counts, a stall mid-run in full); those still held at the end are
/// only counted, in the label `after_last_sample`.
pub struct AgeSeries {
    series: Series,
    newest_sample_ns: u64,
    held_ns: Vec<u64>,
    /// Held results beyond [`AgeSeries::MAX_HELD`] (a source that died long before the end).
    dropped: u64,
}

impl AgeSeries {
    /// Results held at most: 20 s of a 1 kHz loop with three estimators, then only counted.
    const MAX_HELD: usize = 60_000;

    pub fn new(name: &str) -> Self {
        Self {
            series: Series::new(name),
            newest_sample_ns: 0,
            held_ns: Vec::new(),
            dropped: 0,
        }
    }

    /// A result made from the sample stamped `sample_ns` was published at `result_ns`.
    pub fn record(&mut self, sample_ns: u64, result_ns: u64) {
        if !self.series.is_on() {
            return;
        }
        let age_ns = result_ns.saturating_sub(sample_ns);
        if sample_ns > self.newest_sample_ns {
            self.newest_sample_ns = sample_ns;
            for held in self.held_ns.drain(..) {
                self.series.record(held);
            }
            self.series.record(age_ns);
        } else if self.held_ns.len() < Self::MAX_HELD {
            self.held_ns.push(age_ns);
        } else {
            self.dropped += 1;
        }
    }

    /// Results made after the newest sample so far: at the end, after the source's last.
    pub fn after_last_sample(&self) -> u64 {
        self.held_ns.len() as u64 + self.dropped
    }
}

impl Drop for AgeSeries {
    fn drop(&mut self) {
        if self.series.is_on() {
            let after_last = self.after_last_sample();
            self.series.set_label("after_last_sample", after_last);
        }
    }
}

/// Writes this process's file (`DIR/{process}.json`) if recording is on; returns its path.
pub fn write() -> anyhow::Result<Option<PathBuf>> {
    let Some((path, text)) = with_registry(|r| {
        let r = r.as_ref()?;
        let mut series = Vec::new();
        for (labels, histogram) in &r.series {
            let mut bytes = Vec::new();
            if let Err(e) = V2DeflateSerializer::new().serialize(histogram, &mut bytes) {
                tracing::error!("cannot encode a histogram: {e:?}");
                continue;
            }
            let mut entry = labels.clone();
            entry.insert(
                "histogram".to_string(),
                Value::from(base64::engine::general_purpose::STANDARD.encode(&bytes)),
            );
            series.push(Value::Object(entry));
        }
        let file = serde_json::json!({
            "process": r.process,
            "series": series,
            "values": r.values,
        });
        Some((r.dir.join(format!("{}.json", r.process)), file.to_string()))
    }) else {
        return Ok(None);
    };
    std::fs::write(&path, text)
        .map_err(|e| anyhow::anyhow!("{}: cannot write bench figures: {e}", path.display()))?;
    Ok(Some(path))
}

/// One series read back.
pub struct RecordedSeries {
    pub labels: Map<String, Value>,
    pub histogram: Histogram<u64>,
}

impl RecordedSeries {
    pub fn name(&self) -> &str {
        self.label("name").unwrap_or("")
    }

    pub fn label(&self, key: &str) -> Option<&str> {
        self.labels.get(key).and_then(Value::as_str)
    }

    pub fn number(&self, key: &str) -> Option<u64> {
        self.labels.get(key).and_then(Value::as_u64)
    }
}

/// One process's file read back.
pub struct Recorded {
    pub process: String,
    pub series: Vec<RecordedSeries>,
    pub values: Map<String, Value>,
}

/// Reads one file written by [`write`].
pub fn read_file(path: &Path) -> anyhow::Result<Recorded> {
    let what = |e: String| anyhow::anyhow!("{}: {e}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| what(e.to_string()))?;
    let file: Value = serde_json::from_str(&text).map_err(|e| what(e.to_string()))?;
    let process = file["process"]
        .as_str()
        .ok_or_else(|| what("no `process`".into()))?
        .to_string();
    let mut series = Vec::new();
    for entry in file["series"].as_array().into_iter().flatten() {
        let Some(mut labels) = entry.as_object().cloned() else {
            return Err(what("a series is not an object".into()));
        };
        let encoded = labels
            .remove("histogram")
            .and_then(|v| v.as_str().map(str::to_string))
            .ok_or_else(|| what("a series has no `histogram`".into()))?;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(encoded)
            .map_err(|e| what(format!("histogram is not base64: {e}")))?;
        let histogram: Histogram<u64> = Deserializer::new()
            .deserialize(&mut bytes.as_slice())
            .map_err(|e| what(format!("histogram does not decode: {e:?}")))?;
        series.push(RecordedSeries { labels, histogram });
    }
    let values = file["values"].as_object().cloned().unwrap_or_default();
    Ok(Recorded {
        process,
        series,
        values,
    })
}

/// Reads every `*.json` file of `dir`, by process name.
pub fn read_dir(dir: &Path) -> anyhow::Result<BTreeMap<String, Recorded>> {
    let mut found = BTreeMap::new();
    let entries = std::fs::read_dir(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|x| x == "json") {
            let recorded = read_file(&path)?;
            found.insert(recorded.process.clone(), recorded);
        }
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ages_after_the_sources_last_sample_are_only_counted() {
        // Recording on for this series alone (the registry is the process's, shared by tests
        // running in parallel).
        let mut ages = AgeSeries::new("sample_to_estimate");
        ages.series.histogram = Some(histogram());
        // Two results per sample, then a stall (the sample reused three times) that the next
        // sample ends, then the source stops and results go on from its last sample.
        ages.record(1_000, 1_100);
        ages.record(1_000, 1_200);
        ages.record(2_000, 2_100);
        for late in [7_000, 12_000, 17_000] {
            ages.record(2_000, late);
        }
        ages.record(20_000, 20_300);
        for after in [25_000, 30_000, 35_000, 40_000] {
            ages.record(20_000, after);
        }
        let counted = ages.series.histogram.clone().unwrap();
        assert_eq!(counted.len(), 7);
        // The stall's 15 µs counts; what came after the last sample (up to 20 µs) does not.
        assert!(counted.max() >= 15_000 && counted.max() < 16_000);
        assert_eq!(ages.after_last_sample(), 4);
        // Off again before the drop, which would hand the series to a registry.
        ages.series.histogram = None;
    }

    #[test]
    fn series_round_trip_through_the_file() {
        let dir = tempfile_dir();
        assert!(write().unwrap().is_none(), "off until enabled");
        enable(&dir, "probe");
        {
            let mut s = Series::new("hop").label("from", "imu");
            for v in [1_000, 2_000, 3_000, 1_000_000] {
                s.record(v);
            }
        }
        value("ticks", Value::from(7));
        let path = write().unwrap().unwrap();
        let back = read_file(&path).unwrap();
        assert_eq!(back.process, "probe");
        assert_eq!(back.values["ticks"], 7);
        let s = &back.series[0];
        assert_eq!((s.name(), s.label("from")), ("hop", Some("imu")));
        assert_eq!(s.histogram.len(), 4);
        assert_eq!(s.histogram.value_at_quantile(0.5), 2_000);
        assert!(s.histogram.max() >= 1_000_000);
        std::fs::remove_dir_all(dir).unwrap();
    }

    fn tempfile_dir() -> PathBuf {
        let dir = std::env::temp_dir().join(format!("shmfusion-bench-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }
}

//! What the bridge counts: samples moved each way, drops of its bounded queues, and refusals by
//! reason. Logged when something was dropped or refused (at most every few seconds) and printed
//! as one JSON line when the bridge stops.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::wire::Refusal;

#[derive(Debug, Default)]
pub struct Stats {
    /// Samples handed to Zenoh.
    pub exported: AtomicU64,
    /// Samples the export queue had no room for (the network was slower than the pipeline).
    pub export_dropped: AtomicU64,
    /// Samples republished on the local bus.
    pub imported: AtomicU64,
    /// Samples from the network the import queue had no room for.
    pub import_dropped: AtomicU64,
    refused: [AtomicU64; Refusal::ALL.len()],
}

impl Stats {
    pub fn refuse(&self, why: Refusal) {
        self.refused[why as usize].fetch_add(1, Ordering::Relaxed);
    }

    pub fn refused(&self, why: Refusal) -> u64 {
        self.refused[why as usize].load(Ordering::Relaxed)
    }

    pub fn refused_total(&self) -> u64 {
        Refusal::ALL.iter().map(|r| self.refused(*r)).sum()
    }

    /// Drops and refusals together: what the periodic log line watches.
    pub fn trouble(&self) -> u64 {
        self.export_dropped.load(Ordering::Relaxed)
            + self.import_dropped.load(Ordering::Relaxed)
            + self.refused_total()
    }

    /// The counts as JSON; `export_gaps` are samples the exporter's iceoryx2 queues lost
    /// before it read them (sequence gaps).
    pub fn json(&self, process: &str, export_gaps: u64) -> serde_json::Value {
        let refused: BTreeMap<&str, u64> = Refusal::ALL
            .iter()
            .map(|r| (r.name(), self.refused(*r)))
            .collect();
        serde_json::json!({
            "process": process,
            "exported": self.exported.load(Ordering::Relaxed),
            "export_dropped": self.export_dropped.load(Ordering::Relaxed),
            "export_gaps": export_gaps,
            "imported": self.imported.load(Ordering::Relaxed),
            "import_dropped": self.import_dropped.load(Ordering::Relaxed),
            "refused": refused,
        })
    }
}

//! The health bookkeeping of every watched publisher, and its classification.

use std::collections::HashMap;

use shm_types::{FixedName, Header, HealthEntry, HealthReport, HealthState, MAX_HEALTH_ENTRIES};
use shmfusion_runtime::topology::PublishedChannel;

use crate::liveness::NodeLiveness;

/// A publisher faster than this multiple of its nominal rate is flooding.
const FLOOD_FACTOR: f64 = 2.0;
/// The shortest silence that counts as stale.
const MIN_STALE_NS: u64 = 50_000_000;

struct Track {
    label: String,
    /// The publishing process, whose node's liveness counts.
    process: String,
    nominal_rate_hz: f64,
    received: u64,
    received_at_last_report: u64,
    last_report_ns: Option<u64>,
    newest_publish_ns: Option<u64>,
    gaps: u64,
    state: HealthState,
}

pub struct Monitor {
    tracks: Vec<Track>,
    stale_after_periods: f64,
}

impl Monitor {
    pub fn new(watched: &[PublishedChannel], stale_after_periods: f64) -> Self {
        if watched.len() > MAX_HEALTH_ENTRIES {
            tracing::warn!(
                watched = watched.len(),
                "only the first {MAX_HEALTH_ENTRIES} publishers fit in a health report"
            );
        }
        let tracks = watched
            .iter()
            .map(|c| Track {
                label: c.topic(),
                process: c.process.clone(),
                nominal_rate_hz: c.rate_hz,
                received: 0,
                received_at_last_report: 0,
                last_report_ns: None,
                newest_publish_ns: None,
                gaps: 0,
                state: HealthState::Waiting,
            })
            .collect();
        Self {
            tracks,
            stale_after_periods,
        }
    }

    /// Records one sample of publisher `index`.
    pub fn saw(&mut self, index: usize, header: &Header) {
        let t = &mut self.tracks[index];
        t.received += 1;
        t.newest_publish_ns = Some(
            t.newest_publish_ns
                .map_or(header.publish_ns, |p| p.max(header.publish_ns)),
        );
    }

    pub fn set_gaps(&mut self, index: usize, gaps: u64) {
        self.tracks[index].gaps = gaps;
    }

    /// Classifies every publisher at `now_ns` and builds the report. `nodes` is iceoryx2's node
    /// listing (`None` if it failed: then liveness is judged by silence alone).
    pub fn report(
        &mut self,
        now_ns: u64,
        nodes: Option<&HashMap<String, NodeLiveness>>,
    ) -> HealthReport {
        let mut report = HealthReport::default();
        let stale_after_periods = self.stale_after_periods;
        for (slot, t) in self.tracks.iter_mut().enumerate() {
            let window_s = t
                .last_report_ns
                .map(|last| now_ns.saturating_sub(last) as f64 * 1e-9);
            let rate_hz = match window_s {
                Some(w) if w > 0.0 => (t.received - t.received_at_last_report) as f64 / w,
                _ => 0.0,
            };
            t.received_at_last_report = t.received;
            t.last_report_ns = Some(now_ns);
            let age_ns = t.newest_publish_ns.map(|p| now_ns.saturating_sub(p));
            let node = nodes.map(|n| n.get(&t.process).copied());
            let node_alive = matches!(node, Some(Some(NodeLiveness::Alive)));
            // Never below 50 ms: a scheduler hiccup on a loaded machine is not a stalled publisher.
            let stale_after_ns =
                ((stale_after_periods * 1e9 / t.nominal_rate_hz) as u64).max(MIN_STALE_NS);
            let state = classify(
                node,
                age_ns,
                stale_after_ns,
                rate_hz,
                t.nominal_rate_hz,
                window_s.is_some(),
            );
            if state != t.state {
                tracing::info!(
                    publisher = %t.label,
                    from = ?t.state,
                    to = ?state,
                    age_ms = age_ns.map(|a| a as f64 * 1e-6),
                    "health changed"
                );
                t.state = state;
            }
            if slot < MAX_HEALTH_ENTRIES {
                report.entries[slot] = HealthEntry {
                    name: FixedName::new(&t.label),
                    state: state as u32,
                    node_alive,
                    nominal_rate_hz: t.nominal_rate_hz,
                    rate_hz,
                    last_seen_age_ns: age_ns.unwrap_or(u64::MAX),
                    received: t.received,
                    sequence_gaps: t.gaps,
                    ..Default::default()
                };
                report.count += 1;
            }
        }
        report.header.sample_ns = now_ns;
        report
    }
}

/// The verdict on one publisher. `node` is `None` when liveness is unknown, `Some(None)` when
/// its node is not listed at all.
fn classify(
    node: Option<Option<NodeLiveness>>,
    age_ns: Option<u64>,
    stale_after_ns: u64,
    rate_hz: f64,
    nominal_rate_hz: f64,
    rate_known: bool,
) -> HealthState {
    match (node, age_ns) {
        (Some(Some(NodeLiveness::Dead)), _) => HealthState::Dead,
        // Seen before, and now its node is gone from the listing.
        (Some(None), Some(_)) => HealthState::Dead,
        (_, None) => HealthState::Waiting,
        (_, Some(age)) if age > stale_after_ns => HealthState::Stale,
        _ if rate_known && rate_hz > FLOOD_FACTOR * nominal_rate_hz => HealthState::Flood,
        _ => HealthState::Ok,
    }
}

/// The compact table printed once per report.
pub fn table(report: &HealthReport) -> String {
    let mut out =
        String::from("publisher                state    rate/nominal Hz   age ms   gaps\n");
    for e in &report.entries[..report.count as usize] {
        let state = match e.state {
            1 => "OK",
            2 => "STALE",
            3 => "DEAD",
            4 => "FLOOD",
            _ => "WAITING",
        };
        let age = if e.last_seen_age_ns == u64::MAX {
            "-".to_string()
        } else {
            format!("{:.1}", e.last_seen_age_ns as f64 * 1e-6)
        };
        out.push_str(&format!(
            "{:<24} {:<8} {:>7.1}/{:<7.1} {:>8} {:>6}\n",
            e.name.as_str(),
            state,
            e.rate_hz,
            e.nominal_rate_hz,
            age,
            e.sequence_gaps
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(owner: &str, rate: f64) -> PublishedChannel {
        PublishedChannel {
            channel: shm_types::Channel::Imu,
            owner: owner.to_string(),
            process: owner.to_string(),
            rate_hz: rate,
        }
    }

    fn header(publish_ns: u64) -> Header {
        Header {
            publish_ns,
            ..Default::default()
        }
    }

    #[test]
    fn classifies_waiting_ok_stale_flood_and_dead() {
        let mut m = Monitor::new(&[channel("imu", 100.0)], 3.0);
        let alive = HashMap::from([("imu".to_string(), NodeLiveness::Alive)]);
        let r = m.report(0, Some(&alive));
        assert_eq!(r.entries[0].state, HealthState::Waiting as u32);
        for i in 0..100 {
            m.saw(0, &header(i * 10_000_000));
        }
        let r = m.report(1_000_000_000, Some(&alive));
        assert_eq!(r.entries[0].state, HealthState::Ok as u32);
        assert!((r.entries[0].rate_hz - 100.0).abs() < 1e-9);
        // Silent for 60 ms (> 3 periods and > 50 ms): stale, though alive.
        let r = m.report(1_050_000_001, Some(&alive));
        assert_eq!(r.entries[0].state, HealthState::Stale as u32);
        // 300 samples in one second: flood.
        for i in 0..300 {
            m.saw(0, &header(1_050_000_001 + i * 3_000_000));
        }
        let r = m.report(1_950_000_001, Some(&alive));
        assert_eq!(r.entries[0].state, HealthState::Flood as u32);
        let dead = HashMap::from([("imu".to_string(), NodeLiveness::Dead)]);
        assert_eq!(
            m.report(1_955_000_000, Some(&dead)).entries[0].state,
            HealthState::Dead as u32
        );
        assert_eq!(
            m.report(1_960_000_000, Some(&HashMap::new())).entries[0].state,
            HealthState::Dead as u32
        );
        assert!(table(&m.report(1_970_000_000, None)).contains("/imu/imu"));
    }
}

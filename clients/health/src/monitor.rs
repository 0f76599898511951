//! The health bookkeeping of every watched publisher, and its classification.
//!
//! The monitor is evaluated at its detection rate (every [`crate::DETECTION_PERIOD_NS`]), not
//! only when it reports: a kill is seen within one detection period of iceoryx2 listing the node
//! dead, a silence within one detection period of passing its stale deadline.

use std::collections::HashMap;

use shm_types::PublishedChannel;
use shm_types::{
    CorruptCounts, FixedName, Header, HealthEntry, HealthReport, HealthState, ReportTrigger,
    MAX_HEALTH_ENTRIES,
};
use shmfusion_runtime::screen::{self, Fault};

use crate::liveness::NodeLiveness;
use crate::rate_window::RateWindow;

use shm_types::rules::{stale_after_ns, FLOOD_FACTOR};

/// Lateness beyond two periods that a publisher may show before the monitor lists the nodes
/// afresh (a scheduler hiccup, not yet a suspicion).
const LISTING_SLACK_NS: u64 = 2_000_000;
/// The rate is not judged before this much of its window (a second, [`RateWindow`]) has
/// passed: a flood shows within a fifth of a second.
const MIN_RATE_WINDOW_NS: u64 = 200_000_000;
/// Samples a window may hold beyond [`FLOOD_FACTOR`] × nominal before it is a flood: a slow
/// channel (5 Hz GNSS) has one or two in a short window, which is no rate yet.
const FLOOD_SLACK_SAMPLES: f64 = 2.0;

struct Track {
    label: String,
    /// The publishing process, whose node's liveness counts.
    process: String,
    nominal_rate_hz: f64,
    stale_after_ns: u64,
    received: u64,
    /// Samples counted by publish time over the last second.
    window: RateWindow,
    /// Whether the window holds more than a flood's worth at the last evaluation.
    flooding: bool,
    newest_publish_ns: Option<u64>,
    gaps: u64,
    corrupt: CorruptCounts,
    corrupt_at_last_report: u64,
    state: HealthState,
    previous_state: HealthState,
    changed_ns: u64,
    rate_hz: f64,
    node_alive: bool,
    /// Its publisher was replaced (its sequence started over) since the last evaluation.
    restarted: bool,
}

impl Track {
    /// Measures the rate at `now_ns` (0 while the window is short) and whether it is a flood.
    fn measure_rate(&mut self, now_ns: u64) {
        let measured = self.window.measure(now_ns, MIN_RATE_WINDOW_NS);
        self.rate_hz = measured.map_or(0.0, |m| m.rate_hz());
        self.flooding = measured.is_some_and(|m| {
            m.count as f64 > FLOOD_FACTOR * self.nominal_rate_hz * m.span_s + FLOOD_SLACK_SAMPLES
        });
    }
}

/// One change of state, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    pub publisher: String,
    pub from: HealthState,
    pub to: HealthState,
}

pub struct Monitor {
    tracks: Vec<Track>,
    started_ns: u64,
}

impl Monitor {
    pub fn new(watched: &[PublishedChannel], stale_after_periods: f64, now_ns: u64) -> Self {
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
                // The one staleness rule: never below 50 ms, a scheduler hiccup on a loaded
                // machine is not a stall.
                stale_after_ns: stale_after_ns(c.rate_hz, stale_after_periods),
                received: 0,
                window: RateWindow::default(),
                flooding: false,
                newest_publish_ns: None,
                gaps: 0,
                corrupt: CorruptCounts::default(),
                corrupt_at_last_report: 0,
                state: HealthState::Waiting,
                previous_state: HealthState::Waiting,
                changed_ns: 0,
                rate_hz: 0.0,
                node_alive: false,
                restarted: false,
            })
            .collect();
        Self {
            tracks,
            started_ns: now_ns,
        }
    }

    /// Records one sample of publisher `index` and its screening verdict.
    pub fn saw(&mut self, index: usize, header: &Header, fault: Option<Fault>) {
        self.saw_at(index, header, fault, header.publish_ns);
    }

    /// [`Monitor::saw`] of a sample that counts as published at `at_ns` on this host's clock:
    /// an imported sample's header holds another host's times, so the monitor takes the time
    /// it received it instead.
    pub fn saw_at(&mut self, index: usize, header: &Header, fault: Option<Fault>, at_ns: u64) {
        let t = &mut self.tracks[index];
        t.received += 1;
        t.window.saw(at_ns);
        t.newest_publish_ns = Some(t.newest_publish_ns.map_or(at_ns, |p| p.max(at_ns)));
        if let Some(fault) = fault {
            if t.corrupt.total() == 0 {
                tracing::warn!(publisher = %t.label, ?fault, seq = header.seq, "corrupt sample");
            }
            screen::count(&mut t.corrupt, fault);
        }
    }

    /// Whether liveness needs a fresh node listing at `now_ns`: some publisher is behind (no
    /// sample for two of its periods plus [`LISTING_SLACK_NS`], as a killed one is), or its
    /// node was not alive in the last one.
    pub fn needs_listing(&self, now_ns: u64) -> bool {
        self.tracks.iter().any(|t| {
            let behind = t.newest_publish_ns.is_some_and(|p| {
                now_ns.saturating_sub(p) > (2e9 / t.nominal_rate_hz) as u64 + LISTING_SLACK_NS
            });
            behind || (t.newest_publish_ns.is_some() && !t.node_alive)
        })
    }

    /// The publisher of `index` was replaced: its sequence started over. A restart faster than
    /// the node listing notices the death is still one: the next evaluation reports it DEAD,
    /// the one after that OK again.
    pub fn restarted(&mut self, index: usize) {
        self.tracks[index].restarted = true;
    }

    pub fn set_gaps(&mut self, index: usize, gaps: u64) {
        self.tracks[index].gaps = gaps;
    }

    /// Classifies every publisher at `now_ns`; returns the changes of state, each already
    /// logged. `nodes` is iceoryx2's node listing (`None` if it failed: then liveness is judged
    /// by silence alone).
    pub fn evaluate(
        &mut self,
        now_ns: u64,
        nodes: Option<&HashMap<String, NodeLiveness>>,
    ) -> Vec<Transition> {
        let mut transitions = Vec::new();
        for t in &mut self.tracks {
            t.measure_rate(now_ns);
            let age_ns = t.newest_publish_ns.map(|p| now_ns.saturating_sub(p));
            let node = nodes.map(|n| n.get(&t.process).copied());
            t.node_alive = matches!(node, Some(Some(NodeLiveness::Alive)));
            let state = if std::mem::take(&mut t.restarted) {
                HealthState::Dead
            } else {
                classify(node, age_ns, t.stale_after_ns, t.flooding)
            };
            if state != t.state {
                let since_start = now_ns.saturating_sub(self.started_ns);
                let age = age_ns.map_or("-".to_string(), duration);
                let rate = format!("{:.1} Hz", t.rate_hz);
                let since_start = duration(since_start);
                // Coming to OK (a start, a recovery) is what should happen; anything else is
                // a fault worth a warning.
                if state == HealthState::Ok {
                    tracing::info!(publisher = %t.label, from = %t.state, to = %state, %age, %rate, %since_start, "health changed");
                } else {
                    tracing::warn!(publisher = %t.label, from = %t.state, to = %state, %age, %rate, %since_start, "health changed");
                }
                transitions.push(Transition {
                    publisher: t.label.clone(),
                    from: t.state,
                    to: state,
                });
                t.previous_state = t.state;
                t.state = state;
                t.changed_ns = now_ns;
            }
        }
        transitions
    }

    /// The report of the latest evaluation, built at `now_ns`. A periodic report also logs
    /// the corrupt samples counted since the previous one.
    pub fn report(&mut self, now_ns: u64, trigger: ReportTrigger) -> HealthReport {
        let mut report = HealthReport {
            trigger: trigger as u32,
            ..Default::default()
        };
        for (slot, t) in self.tracks.iter_mut().enumerate() {
            if trigger == ReportTrigger::Periodic && t.corrupt.total() > t.corrupt_at_last_report {
                tracing::warn!(
                    publisher = %t.label,
                    new = t.corrupt.total() - t.corrupt_at_last_report,
                    counts = ?t.corrupt,
                    "corrupt samples"
                );
                t.corrupt_at_last_report = t.corrupt.total();
            }
            if slot >= MAX_HEALTH_ENTRIES {
                continue;
            }
            report.entries[slot] = HealthEntry {
                name: FixedName::new(&t.label),
                state: t.state as u32,
                node_alive: t.node_alive,
                nominal_rate_hz: t.nominal_rate_hz,
                rate_hz: t.rate_hz,
                last_seen_age_ns: t
                    .newest_publish_ns
                    .map_or(u64::MAX, |p| now_ns.saturating_sub(p)),
                received: t.received,
                sequence_gaps: t.gaps,
                previous_state: t.previous_state as u32,
                changed_ns: t.changed_ns,
                corrupt: t.corrupt,
                ..Default::default()
            };
            report.count += 1;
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
    flooding: bool,
) -> HealthState {
    match (node, age_ns) {
        (Some(Some(NodeLiveness::Dead)), _) => HealthState::Dead,
        // Seen before, and now its node is gone from the listing.
        (Some(None), Some(_)) => HealthState::Dead,
        (_, None) => HealthState::Waiting,
        (_, Some(age)) if age > stale_after_ns => HealthState::Stale,
        _ if flooding => HealthState::Flood,
        _ => HealthState::Ok,
    }
}

/// The name of a [`HealthState`] number, for people.
pub fn state_name(state: u32) -> &'static str {
    HealthState::from_code(state).map_or("?", HealthState::name)
}

/// A duration for people: `0.4 ms`, `12 ms`, `1.5 s`, `3 min`.
pub fn duration(ns: u64) -> String {
    let ms = ns as f64 * 1e-6;
    if ms < 10.0 {
        format!("{ms:.1} ms")
    } else if ms < 1000.0 {
        format!("{ms:.0} ms")
    } else if ms < 60_000.0 {
        format!("{:.1} s", ms / 1000.0)
    } else {
        format!("{:.0} min", ms / 60_000.0)
    }
}

/// The compact table printed once per report, ended by an empty line (which is how `up`
/// tells one table from the next).
pub fn table(report: &HealthReport) -> String {
    let entries = &report.entries[..report.count as usize];
    // As wide as the longest name, so that `/magnetometer/magnetometer` keeps the columns.
    let width = entries
        .iter()
        .map(|e| e.name.as_str().chars().count())
        .max()
        .unwrap_or(0)
        .max(25);
    let mut out = format!(
        "{:<width$} state     rate     nominal      age    gaps  corrupt\n",
        "publisher"
    );
    for e in entries {
        let age = if e.last_seen_age_ns == u64::MAX {
            "-".to_string()
        } else {
            duration(e.last_seen_age_ns)
        };
        out.push_str(&format!(
            "{:<width$} {:<7} {:>6.1} Hz {:>6.0} Hz {:>8} {:>7} {:>8}\n",
            e.name.as_str(),
            state_name(e.state),
            e.rate_hz,
            e.nominal_rate_hz,
            age,
            e.sequence_gaps,
            e.corrupt.total()
        ));
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(owner: &str, rate: f64) -> PublishedChannel {
        PublishedChannel {
            channel: shm_types::Channel::Sensor(shm_types::SensorKind::Imu),
            owner: owner.to_string(),
            process: owner.to_string(),
            rate_hz: rate,
            imported_from: None,
        }
    }

    fn header(seq: u64, publish_ns: u64) -> Header {
        Header {
            seq,
            publish_ns,
            sample_ns: publish_ns,
            ..Default::default()
        }
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn a_fresh_node_listing_is_needed_once_a_publisher_falls_behind_or_its_node_was_not_alive() {
        let mut m = Monitor::new(&[channel("imu", 100.0)], 3.0, 0);
        let alive = HashMap::from([("imu".to_string(), NodeLiveness::Alive)]);
        assert!(
            !m.needs_listing(0),
            "nothing seen yet: the periodic refresh covers it"
        );
        m.saw(0, &header(0, 0), None);
        m.evaluate(MS, Some(&alive));
        assert!(
            !m.needs_listing(15 * MS),
            "within two periods and the slack"
        );
        assert!(m.needs_listing(23 * MS), "two periods and the slack behind");
        m.saw(0, &header(1, 20 * MS), None);
        m.evaluate(21 * MS, Some(&HashMap::new()));
        assert!(
            m.needs_listing(22 * MS),
            "its node was missing from the last listing"
        );
    }

    #[test]
    fn classifies_waiting_ok_stale_flood_and_dead_at_each_evaluation() {
        let mut m = Monitor::new(&[channel("imu", 100.0)], 3.0, 0);
        let alive = HashMap::from([("imu".to_string(), NodeLiveness::Alive)]);
        assert!(m.evaluate(0, Some(&alive)).is_empty(), "still waiting");
        // 100 Hz for a second, evaluated every 10 ms: OK from the first sample on.
        let mut changes = Vec::new();
        for i in 0..100 {
            m.saw(0, &header(i, i * 10 * MS), None);
            changes.extend(m.evaluate(i * 10 * MS + MS, Some(&alive)));
        }
        assert_eq!(changes.len(), 1, "{changes:?}");
        assert_eq!(changes[0].to, HealthState::Ok);
        let r = m.report(991 * MS, ReportTrigger::Periodic);
        assert_eq!(r.entries[0].state, HealthState::Ok as u32);
        assert!(
            (r.entries[0].rate_hz - 100.0).abs() < 2.0,
            "{}",
            r.entries[0].rate_hz
        );
        // Silent: stale once more than 50 ms (> 3 periods) passed, not before.
        assert!(m.evaluate(1_040 * MS, Some(&alive)).is_empty());
        let t = m.evaluate(1_051 * MS, Some(&alive));
        assert_eq!(t[0].to, HealthState::Stale);
        // 300 samples in 300 ms: flood as soon as the window shows it.
        let mut flood_at = None;
        for i in 0..300 {
            let at = 1_100 * MS + i * MS;
            m.saw(0, &header(100 + i, at), None);
            if m.evaluate(at, Some(&alive))
                .iter()
                .any(|t| t.to == HealthState::Flood)
            {
                flood_at.get_or_insert(at);
            }
        }
        assert!(flood_at.is_some_and(|t| t < 1_300 * MS), "{flood_at:?}");
        // Killed: dead at the first evaluation that sees the node dead, then gone.
        let dead = HashMap::from([("imu".to_string(), NodeLiveness::Dead)]);
        let t = m.evaluate(1_405 * MS, Some(&dead));
        assert_eq!(
            (t[0].from, t[0].to),
            (HealthState::Flood, HealthState::Dead)
        );
        assert!(m.evaluate(1_415 * MS, Some(&HashMap::new())).is_empty());
        let r = m.report(1_416 * MS, ReportTrigger::Transition);
        assert_eq!(r.trigger, ReportTrigger::Transition as u32);
        assert_eq!(r.entries[0].previous_state, HealthState::Flood as u32);
        assert_eq!(r.entries[0].changed_ns, 1_405 * MS);
        assert!(table(&r).contains("/imu/imu"));
    }

    #[test]
    fn a_long_name_widens_the_table_instead_of_shifting_its_row() {
        let mut m = Monitor::new(
            &[
                channel("imu", 200.0),
                channel("magnetometer_of_the_arm", 50.0),
            ],
            3.0,
            0,
        );
        let text = table(&m.report(MS, ReportTrigger::Periodic));
        let lines: Vec<&str> = text.lines().filter(|l| !l.is_empty()).collect();
        assert_eq!(lines.len(), 3, "{text}");
        let column = lines[0].find("state").unwrap();
        assert!(column > "/imu/magnetometer_of_the_arm".len(), "{text}");
        for row in &lines[1..] {
            assert_eq!(row.find("WAITING"), Some(column), "{text}");
        }
    }

    #[test]
    fn a_publisher_restarted_faster_than_the_listing_is_dead_then_ok() {
        let mut m = Monitor::new(&[channel("gnss", 5.0)], 3.0, 0);
        let alive = HashMap::from([("gnss".to_string(), NodeLiveness::Alive)]);
        m.saw(0, &header(0, 0), None);
        assert_eq!(m.evaluate(MS, Some(&alive))[0].to, HealthState::Ok);
        // Killed and back within 220 ms: the listing saw it alive throughout.
        m.saw(0, &header(0, 220 * MS), None);
        m.restarted(0);
        let t = m.evaluate(221 * MS, Some(&alive));
        assert_eq!((t[0].from, t[0].to), (HealthState::Ok, HealthState::Dead));
        let t = m.evaluate(231 * MS, Some(&alive));
        assert_eq!((t[0].from, t[0].to), (HealthState::Dead, HealthState::Ok));
    }

    #[test]
    fn corrupt_samples_are_counted_by_kind() {
        let mut m = Monitor::new(&[channel("imu", 100.0)], 3.0, 0);
        m.saw(0, &header(0, 1), Some(Fault::NonFinite));
        m.saw(0, &header(1, 2), Some(Fault::DuplicateSeq));
        m.saw(0, &header(2, 3), Some(Fault::NonFinite));
        m.saw(0, &header(3, 4), None);
        let r = m.report(10, ReportTrigger::Periodic);
        let c = r.entries[0].corrupt;
        assert_eq!((c.non_finite, c.duplicate_seq, c.total()), (2, 1, 3));
        assert_eq!(r.entries[0].received, 4);
    }
}

//! Which channels a configuration's processes publish: what the logger records, the health
//! monitor watches and a bridge may export. (The runtime re-exports this as its `topology`.)
//!
//! [`BridgeSettings::exported`] is defined here, with the channels it picks from, so that the
//! bridge's settings stay below the configuration that holds them.

use shm_types::Channel;

use super::bridge::{pattern_matches, BridgeSettings};
use super::config::{Config, Process};
use super::controller::Trigger;
use super::kind::{sensor_channel, SensorKind};
use super::role::Role;
use super::sensor::Source;

pub use shm_types::PublishedChannel;

/// Whether a sensor process also publishes the simulated truth: a simulated IMU does, at the
/// instant of each of its samples.
pub fn publishes_truth(kind: SensorKind, source: Source) -> bool {
    kind == SensorKind::Imu && source == Source::Sim
}

/// Every channel the processes of `config` publish, in configuration order; a fusion process
/// publishes one fused-state channel per estimator, at the estimator's rate, and a bridge the
/// channels it imports.
pub fn published_channels(config: &Config) -> Vec<PublishedChannel> {
    let mut channels: Vec<PublishedChannel> =
        config.processes.iter().flat_map(channels_of).collect();
    // A controller woken by its estimator's states commands at that estimator's rate (its own
    // `rate_hz` is then only its watchdog's): the health monitor must expect that rate, or a
    // healthy 200 Hz controller looks like twice its nominal rate, a flood.
    for process in &config.processes {
        let Role::Controller(c) = &process.role else {
            continue;
        };
        if c.trigger != Trigger::State {
            continue;
        }
        let state_rate = channels
            .iter()
            .find(|p| p.channel == Channel::Fused && p.owner == c.estimator)
            .map(|p| p.rate_hz);
        if let (Some(rate), Some(command)) = (
            state_rate,
            channels
                .iter_mut()
                .find(|p| p.channel == Channel::Command && p.process == process.name),
        ) {
            command.rate_hz = rate;
        }
    }
    channels
}

/// The channels `config`'s own processes publish: [`published_channels`] without what bridges
/// import (a bridge exports only these, so two bridges never pass a channel back and forth).
pub fn own_channels(config: &Config) -> Vec<PublishedChannel> {
    published_channels(config)
        .into_iter()
        .filter(|c| c.imported_from.is_none())
        .collect()
}

impl BridgeSettings {
    /// The channels of `config` that [`BridgeSettings::export`] names.
    pub fn exported(&self, config: &Config) -> Vec<PublishedChannel> {
        own_channels(config)
            .into_iter()
            .filter(|c| self.export.iter().any(|p| pattern_matches(p, &c.path())))
            .collect()
    }
}

/// The channels one process publishes (what a health monitor counts it as).
pub fn channels_of(process: &Process) -> Vec<PublishedChannel> {
    let own = |channel, rate_hz| PublishedChannel {
        channel,
        owner: process.name.clone(),
        process: process.name.clone(),
        rate_hz,
        imported_from: None,
    };
    match &process.role {
        Role::Sensor(s) => {
            let mut channels = vec![own(sensor_channel(s.kind), s.rate_hz)];
            if publishes_truth(s.kind, s.source) {
                channels.push(own(Channel::Truth, s.rate_hz));
            }
            channels
        }
        Role::Fusion(f) => f
            .estimators
            .iter()
            .map(|e| PublishedChannel {
                channel: Channel::Fused,
                owner: e.name.clone(),
                process: process.name.clone(),
                rate_hz: e.rate_hz,
                imported_from: None,
            })
            .collect(),
        Role::Controller(c) => vec![own(Channel::Command, c.rate_hz)],
        Role::Health(h) => vec![own(Channel::Health, h.rate_hz)],
        Role::Logger(_) | Role::Foxglove(_) => Vec::new(),
        Role::Bridge(bridge) => bridge
            .imported
            .iter()
            .map(|i| PublishedChannel {
                channel: i.channel,
                owner: i.owner.clone(),
                process: process.name.clone(),
                rate_hz: i.rate_hz,
                imported_from: Some(i.remote_prefix.clone()),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_pipeline_publishes_fourteen_channels() {
        let config = Config::load(None).unwrap();
        let channels = published_channels(&config);
        let topics: Vec<_> = channels.iter().map(|c| c.topic()).collect();
        // Six sensors, the IMU's truth, five estimators, controller and health (the logger
        // and the live view publish nothing).
        assert_eq!(topics.len(), 14, "{topics:?}");
        assert!(topics.contains(&"/truth/imu".to_string()));
        assert!(topics.contains(&"/imu/imu".to_string()));
        assert!(topics.contains(&"/odometry/odometry".to_string()));
        assert!(topics.contains(&"/fused/complementary".to_string()));
        let fused: Vec<_> = channels
            .iter()
            .filter(|c| c.channel == Channel::Fused)
            .collect();
        assert_eq!(fused.len(), 5);
        assert!(fused.iter().all(|c| c.process == "fusion"));
        assert!(topics.contains(&"/command/controller".to_string()));
        // Woken by mekf's states (200 Hz), not at its 100 Hz watchdog rate.
        let command = channels
            .iter()
            .find(|c| c.channel == Channel::Command)
            .unwrap();
        assert_eq!(command.rate_hz, 200.0);
        assert!(topics.contains(&"/health/health".to_string()));
        assert!(channels.iter().all(|c| c.imported_from.is_none()));
    }
}

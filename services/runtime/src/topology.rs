//! Which channels a configuration's processes publish: what the logger records and the health
//! monitor watches.

use shm_types::Channel;
use shmfusion_config::{Config, Role, SensorKind, Source};

/// One channel published by one process.
#[derive(Debug, Clone, PartialEq)]
pub struct PublishedChannel {
    pub channel: Channel,
    /// The owner segment of the service name: the publishing process, or for fused states the
    /// estimator (a fusion process publishes one fused-state service per estimator).
    pub owner: String,
    /// The publishing process (its iceoryx2 node name).
    pub process: String,
    /// Its nominal rate, Hz.
    pub rate_hz: f64,
}

impl PublishedChannel {
    /// The log topic and table label: `/{channel}/{owner}`.
    pub fn topic(&self) -> String {
        format!("/{}/{}", self.channel.name(), self.owner)
    }
}

/// The channel a sensor kind publishes (defined with the configuration's kinds).
pub use shmfusion_config::sensor_channel;

/// Whether a sensor process also publishes the simulated truth: a simulated IMU does, at the
/// instant of each of its samples.
pub fn publishes_truth(kind: SensorKind, source: Source) -> bool {
    kind == SensorKind::Imu && source == Source::Sim
}

/// Every channel the processes of `config` publish, in configuration order; a fusion process
/// publishes one fused-state channel per estimator, at the estimator's rate.
pub fn published_channels(config: &Config) -> Vec<PublishedChannel> {
    let mut channels = Vec::new();
    for process in &config.processes {
        let own = |channel, rate_hz| PublishedChannel {
            channel,
            owner: process.name.clone(),
            process: process.name.clone(),
            rate_hz,
        };
        match &process.role {
            Role::Sensor(s) => {
                channels.push(own(sensor_channel(s.kind), s.rate_hz));
                if publishes_truth(s.kind, s.source) {
                    channels.push(own(Channel::Truth, s.rate_hz));
                }
            }
            Role::Fusion(f) => channels.extend(f.estimators.iter().map(|e| PublishedChannel {
                channel: Channel::Fused,
                owner: e.name.clone(),
                process: process.name.clone(),
                rate_hz: e.rate_hz,
            })),
            Role::Controller(c) => channels.push(own(Channel::Command, c.rate_hz)),
            Role::Health(h) => channels.push(own(Channel::Health, h.rate_hz)),
            Role::Logger(_) | Role::Foxglove(_) => {}
        }
    }
    channels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_pipeline_publishes_twelve_channels() {
        let config = Config::load(None).unwrap();
        let channels = published_channels(&config);
        let topics: Vec<_> = channels.iter().map(|c| c.topic()).collect();
        // Five sensors, the IMU's truth, four estimators, controller and health.
        assert_eq!(topics.len(), 12, "{topics:?}");
        assert!(topics.contains(&"/truth/imu".to_string()));
        assert!(topics.contains(&"/imu/imu".to_string()));
        assert!(topics.contains(&"/fused/complementary".to_string()));
        let fused: Vec<_> = channels
            .iter()
            .filter(|c| c.channel == Channel::Fused)
            .collect();
        assert_eq!(fused.len(), 4);
        assert!(fused.iter().all(|c| c.process == "fusion"));
        assert!(topics.contains(&"/command/controller".to_string()));
        assert!(topics.contains(&"/health/health".to_string()));
    }
}

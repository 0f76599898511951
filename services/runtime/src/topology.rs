//! Which channels a configuration's processes publish: what the logger records and the health
//! monitor watches.

use shm_types::Channel;
use shmfusion_config::{Config, Role, SensorKind};

/// One channel published by one process.
#[derive(Debug, Clone, PartialEq)]
pub struct PublishedChannel {
    pub channel: Channel,
    /// The publishing process.
    pub owner: String,
    /// Its nominal rate, Hz.
    pub rate_hz: f64,
}

impl PublishedChannel {
    /// The log topic and table label: `/{channel}/{owner}`.
    pub fn topic(&self) -> String {
        format!("/{}/{}", self.channel.name(), self.owner)
    }
}

/// The channel a sensor kind publishes.
pub fn sensor_channel(kind: SensorKind) -> Channel {
    match kind {
        SensorKind::Imu => Channel::Imu,
        SensorKind::Magnetometer => Channel::Magnetometer,
        SensorKind::Climate => Channel::Climate,
        SensorKind::Ultrasonic => Channel::Ultrasonic,
        SensorKind::Gnss => Channel::Gnss,
    }
}

/// Every channel the processes of `config` publish, in configuration order.
pub fn published_channels(config: &Config) -> Vec<PublishedChannel> {
    config
        .processes
        .iter()
        .filter_map(|process| {
            let (channel, rate_hz) = match &process.role {
                Role::Sensor(s) => (sensor_channel(s.kind), s.rate_hz),
                Role::Fusion(f) => (Channel::Fused, f.rate_hz),
                Role::Controller(c) => (Channel::Command, c.rate_hz),
                Role::Health(h) => (Channel::Health, h.rate_hz),
                Role::Logger(_) => return None,
            };
            Some(PublishedChannel {
                channel,
                owner: process.name.clone(),
                rate_hz,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_pipeline_publishes_eight_channels() {
        let config = Config::load(None).unwrap();
        let channels = published_channels(&config);
        let topics: Vec<_> = channels.iter().map(|c| c.topic()).collect();
        assert_eq!(topics.len(), 8, "{topics:?}");
        assert!(topics.contains(&"/imu/imu".to_string()));
        assert!(topics.contains(&"/fused/fusion".to_string()));
        assert!(topics.contains(&"/command/controller".to_string()));
        assert!(topics.contains(&"/health/health".to_string()));
    }
}

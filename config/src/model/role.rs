//! What a process does: its kind with that kind's settings.

use super::bridge::BridgeSettings;
use super::controller::ControllerSettings;
use super::foxglove::FoxgloveSettings;
use super::fusion::FusionSettings;
use super::health::HealthSettings;
use super::logger::LoggerSettings;
use super::sensor::SensorSettings;

/// What a process does, with the settings only that kind of process has.
// One value per process, never in bulk: boxing the large fusion variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// A driver publishing one sensor's samples (`kind` = imu, magnetometer, ...).
    Sensor(SensorSettings),
    /// The fusion daemon, estimating state from the sensor samples.
    Fusion(FusionSettings),
    /// A client acting on a fusion process's estimate.
    Controller(ControllerSettings),
    /// The health monitor, watching every publisher's rate.
    Health(HealthSettings),
    /// The MCAP logger, recording every sample.
    Logger(LoggerSettings),
    /// The network bridge: exports channels over Zenoh and imports another pipeline's.
    Bridge(BridgeSettings),
    /// The live view: every channel served over the Foxglove WebSocket protocol.
    Foxglove(FoxgloveSettings),
}

impl Role {
    /// The `kind` as written in the file: `"imu"`, `"fusion"`, `"logger"`, ...
    pub fn kind_name(&self) -> &'static str {
        match self {
            Role::Sensor(sensor) => sensor.kind.name(),
            Role::Fusion(_) => "fusion",
            Role::Controller(_) => "controller",
            Role::Health(_) => "health",
            Role::Logger(_) => "logger",
            Role::Bridge(_) => "bridge",
            Role::Foxglove(_) => "foxglove",
        }
    }

    /// The nominal loop or publish rate; `None` for the logger, the bridge and the live view,
    /// which only react to samples.
    pub fn rate_hz(&self) -> Option<f64> {
        match self {
            Role::Sensor(sensor) => Some(sensor.rate_hz),
            Role::Fusion(fusion) => Some(fusion.rate_hz),
            Role::Controller(controller) => Some(controller.rate_hz),
            Role::Health(health) => Some(health.rate_hz),
            Role::Logger(_) | Role::Bridge(_) | Role::Foxglove(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logger_has_no_rate() {
        let role = Role::Logger(LoggerSettings::default());
        assert_eq!(role.rate_hz(), None);
        assert_eq!(role.kind_name(), "logger");
    }
}

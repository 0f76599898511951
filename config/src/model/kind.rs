//! The sensors a driver process can publish, and the channel of each.

use shm_types::Channel;

/// The sensors a driver process can publish: the registry's kinds (`shm_types`).
pub use shm_types::SensorKind;

/// The channel a sensor kind publishes on.
pub fn sensor_channel(kind: SensorKind) -> Channel {
    kind.channel()
}

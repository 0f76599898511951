//! Which channels a configuration's processes publish: what the logger records and the health
//! monitor watches. Defined with the configuration (`shmfusion_config::channels`), so that the
//! configuration can check a bridge's patterns against them.

pub use shmfusion_config::channels::{
    own_channels, published_channels, publishes_truth, PublishedChannel,
};

/// The channel a sensor kind publishes (defined with the configuration's kinds).
pub use shmfusion_config::sensor_channel;

//! The pre-filters (§5.2) in front of the engine's input channels: each configured channel runs
//! its own filter over its values in time order (a vector channel, one filter per axis). A
//! filter may pass a value, replace it (an extrapolated or median value) or reject it; a
//! rejected sample does not reach the estimators and is counted.

use super::sample::Sample;

/// An input channel a pre-filter can sit on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InputChannel {
    Accelerometer,
    Gyro,
    Magnetometer,
    /// The ultrasonic one-way distance.
    Range,
    /// The climate sensor's air temperature.
    AirTemperature,
    /// The climate sensor's air pressure.
    AirPressure,
}

/// A pre-filter method with its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilterSpec {}

/// Which channel runs which filter.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrefilterSettings {
    pub channels: Vec<(InputChannel, FilterSpec)>,
}

/// The running filters of every configured channel.
pub struct ChannelFilters {
    channels: Vec<InputChannel>,
}

impl ChannelFilters {
    pub fn new(settings: &PrefilterSettings) -> Self {
        Self {
            channels: settings.channels.iter().map(|(c, _)| *c).collect(),
        }
    }

    /// `sample` after its channels' filters, or `None` when a filter rejected it.
    pub fn apply(&mut self, sample: &Sample) -> Option<Sample> {
        debug_assert!(self.channels.is_empty());
        Some(*sample)
    }
}

//! The fusion process's pre-filters (dissertation §5.2), one per input channel; an absent
//! channel is not filtered. The table they are read from: `decode/prefilter.rs`.

use serde::Serialize;

/// The channels a pre-filter can sit on, as written in the file.
pub const PREFILTER_CHANNELS: [&str; 6] = [
    "accelerometer",
    "gyro",
    "magnetometer",
    "range",
    "air_temperature",
    "air_pressure",
];

/// One channel's pre-filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ChannelFilter {
    /// Moving median rejecting up to `faults` consecutive faults.
    Median { faults: u32 },
    /// Diagnostic filter with a threshold (eq. 5.12).
    Diagnostic {
        threshold: f64,
        extrapolation: Extrapolation,
        reacquire_after: u32,
    },
    /// Threshold-less diagnostic filter, k = 3.
    ClosestPair,
}

/// How a diagnostic filter fills a rejected value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Extrapolation {
    ZeroOrder,
    FirstOrder,
}

/// Pre-filters by channel, in the order of [`PREFILTER_CHANNELS`]; `None` passes values through.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PrefilterConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<ChannelFilter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro: Option<ChannelFilter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub magnetometer: Option<ChannelFilter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<ChannelFilter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub air_temperature: Option<ChannelFilter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub air_pressure: Option<ChannelFilter>,
}

impl PrefilterConfig {
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// The filter of `channel`, a name of [`PREFILTER_CHANNELS`] (the last for any other).
    pub(crate) fn slot(&mut self, channel: &str) -> &mut Option<ChannelFilter> {
        match channel {
            "accelerometer" => &mut self.accelerometer,
            "gyro" => &mut self.gyro,
            "magnetometer" => &mut self.magnetometer,
            "range" => &mut self.range,
            "air_temperature" => &mut self.air_temperature,
            _ => &mut self.air_pressure,
        }
    }
}

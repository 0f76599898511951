//! A sensor's source table as written back.

use std::path::PathBuf;

use serde::Serialize;

use crate::model::device_source::{
    DeviceScale, DeviceSource, I2cDevice, ReplayFormat, ReplayTiming, SerialFormat,
};

/// How a source table is written back by [`crate::Config::to_toml`]: every default spelt out.
#[derive(Serialize)]
pub(crate) struct SourceTable {
    #[serde(skip_serializing_if = "Option::is_none")]
    path: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bus: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    device: Option<I2cDevice>,
    #[serde(skip_serializing_if = "Option::is_none")]
    address: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    baud: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    format: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    timing: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fast_rate_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    process: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wait_for_subscribers: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    accel_lsb_per_m_s2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gyro_lsb_per_deg_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mag_lsb_per_ut: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_unit_s: Option<f64>,
}

impl SourceTable {
    fn empty() -> Self {
        SourceTable {
            path: None,
            bus: None,
            device: None,
            address: None,
            baud: None,
            format: None,
            timing: None,
            fast_rate_hz: None,
            process: None,
            wait_for_subscribers: None,
            accel_lsb_per_m_s2: None,
            gyro_lsb_per_deg_s: None,
            mag_lsb_per_ut: None,
            time_unit_s: None,
        }
    }

    fn with_scale(mut self, scale: &DeviceScale) -> Self {
        self.accel_lsb_per_m_s2 = Some(scale.accel_lsb_per_m_s2);
        self.gyro_lsb_per_deg_s = Some(scale.gyro_lsb_per_deg_s);
        self.mag_lsb_per_ut = Some(scale.mag_lsb_per_ut);
        self.time_unit_s = Some(scale.time_unit_s);
        self
    }

    /// The table of `source`.
    pub fn new(source: &DeviceSource) -> Self {
        let lossy = |p: &PathBuf| Some(p.to_string_lossy().into_owned());
        match source {
            DeviceSource::Replay(r) => {
                let mut table = SourceTable {
                    path: lossy(&r.path),
                    format: Some(r.format.name()),
                    process: r.process.clone(),
                    wait_for_subscribers: Some(r.wait_for_subscribers.into()),
                    ..SourceTable::empty()
                };
                match r.timing {
                    ReplayTiming::Original => table.timing = Some("original"),
                    ReplayTiming::Fast { rate_hz } => {
                        table.timing = Some("fast");
                        table.fast_rate_hz = Some(rate_hz);
                    }
                }
                match &r.format {
                    ReplayFormat::Device(scale) => table.with_scale(scale),
                    _ => table,
                }
            }
            DeviceSource::Serial(s) => {
                let table = SourceTable {
                    path: lossy(&s.path),
                    baud: Some(s.baud.into()),
                    format: Some(s.format.name()),
                    ..SourceTable::empty()
                };
                match &s.format {
                    SerialFormat::Device(scale) => table.with_scale(scale),
                    SerialFormat::Nmea | SerialFormat::Encoders => table,
                }
            }
            DeviceSource::I2c(i) => SourceTable {
                bus: lossy(&i.bus),
                device: Some(i.device),
                address: Some(i.address.into()),
                ..SourceTable::empty()
            },
        }
    }
}

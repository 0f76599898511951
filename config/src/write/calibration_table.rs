//! The fusion process's `calibration` table as written back.

use serde::Serialize;

use crate::model::{CalibrationSettings, LinearCalibration, SensorCalibration};

/// How a table is written back: the preset or the numbers.
#[derive(Serialize)]
#[serde(untagged)]
pub(crate) enum SensorTable<'a> {
    Preset { preset: &'static str },
    Linear(&'a LinearCalibration),
}

/// The `calibration` table as written back; absent sensors left out.
#[derive(Serialize)]
pub(crate) struct CalibrationTable<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    accel: Option<SensorTable<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gyro: Option<SensorTable<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mag: Option<SensorTable<'a>>,
}

impl<'a> CalibrationTable<'a> {
    pub fn new(settings: &'a CalibrationSettings) -> Option<Self> {
        let table = |c: &'a Option<SensorCalibration>| {
            c.as_ref().map(|c| match c {
                SensorCalibration::Seed => SensorTable::Preset { preset: "seed" },
                SensorCalibration::Linear(linear) => SensorTable::Linear(linear),
            })
        };
        (!settings.is_empty()).then(|| CalibrationTable {
            accel: table(&settings.accel),
            gyro: table(&settings.gyro),
            mag: table(&settings.mag),
        })
    }
}

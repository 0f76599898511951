//! A sensor driver process: its kind, rate and source.

use serde::Serialize;

use super::device_source::DeviceSource;
use super::kind::SensorKind;
use super::polling::Polled;
use super::sim::SimSettings;

/// Settings of a sensor driver process.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSettings {
    pub kind: SensorKind,
    /// Publish rate, hertz: as written, or, for a sensor the polling program polls, the
    /// program's mean rate (polls per cycle / cycle length), which every process (health
    /// monitor, fusion daemon, simulator) then expects of it.
    pub rate_hz: f64,
    pub source: Source,
    /// The settings of a non-simulated source (`[process.replay]`, `[process.serial]`,
    /// `[process.i2c]`); `None` for `sim`.
    pub device: Option<DeviceSource>,
    /// What the simulator makes this sensor read; used when `source` is `sim`.
    pub sim: SimSettings,
    /// Its polls in the polling program; `None` for a sensor on its own fixed rate.
    pub polled: Option<Polled>,
    /// An odometry sensor's wheel radius, track and encoder counts per revolution (the keys
    /// `wheel_radius_m`, `track_m`, `ticks_per_rev`); `None` for every other kind.
    pub wheels: Option<shmfusion_formats::Wheels>,
}

impl SensorSettings {
    /// The simulated device of a `sim` source: the preset's, with an odometry sensor's wheel
    /// geometry as configured (its errors stay the preset's).
    pub fn sim_device(&self) -> shmfusion_sim::SensorSettings {
        match (self.sim.preset.settings(), self.wheels) {
            (shmfusion_sim::SensorSettings::Odometry(mut odometry), Some(wheels)) => {
                odometry.wheels = wheels;
                shmfusion_sim::SensorSettings::Odometry(odometry)
            }
            (settings, _) => settings,
        }
    }
}

/// Where a driver gets its samples. Every source but `sim` has a settings table of the same name
/// (see [`crate::device_source`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// Synthetic samples, so the pipeline runs on any machine without hardware.
    Sim,
    /// A recording: x-io CSV, device lines or a shmfusion MCAP log.
    Replay,
    /// A device on a tty: device lines or NMEA.
    Serial,
    /// A chip on a Linux i2c-dev bus.
    I2c,
}

impl Source {
    /// The `source` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Source::Sim => "sim",
            Source::Replay => "replay",
            Source::Serial => "serial",
            Source::I2c => "i2c",
        }
    }

    /// Every source, for error messages that list the accepted values.
    pub fn all() -> [Source; 4] {
        [Source::Sim, Source::Replay, Source::Serial, Source::I2c]
    }

    /// The inverse of [`Source::name`].
    pub fn from_name(name: &str) -> Option<Source> {
        Source::all()
            .into_iter()
            .find(|source| source.name() == name)
    }
}

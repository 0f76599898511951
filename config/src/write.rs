//! Writing a [`Config`] back as TOML.
//!
//! Used to show the effective configuration (defaults filled in) and to hand a configuration to a
//! child process. The output is the same schema the parser reads, so `parse(to_toml())` gives back
//! an equal `Config`.

use serde::Serialize;

use crate::calibration::CalibrationTable;
use crate::model::{ComplementarySettings, Compression, Config, Role, Source};

/// The file's top level, in the order people expect to read it.
#[derive(Serialize)]
struct File<'a> {
    prefix: &'a str,
    log_dir: String,
    process: Vec<ProcessTable<'a>>,
}

/// One `[[process]]` table: the union of every kind's keys, absent ones left out.
#[derive(Serialize)]
struct ProcessTable<'a> {
    name: &'a str,
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    rate_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    source: Option<Source>,
    #[serde(skip_serializing_if = "Option::is_none")]
    estimator: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stale_after_periods: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    compression: Option<Compression>,
    /// TOML integers are i64; a larger (hand-built) value saturates instead of failing.
    #[serde(skip_serializing_if = "Option::is_none")]
    chunk_size_bytes: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    complementary: Option<&'a ComplementarySettings>,
    #[serde(skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationTable<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sim: Option<SimTable>,
}

/// A `[process.sim]` table.
#[derive(Serialize)]
struct SimTable {
    scenario: String,
    preset: &'static str,
    /// TOML integers are i64; a larger (hand-built) seed saturates.
    seed: i64,
    device_errors: bool,
}

impl<'a> ProcessTable<'a> {
    fn new(name: &'a str, role: &'a Role) -> Self {
        let mut table = ProcessTable {
            name,
            kind: role.kind_name(),
            rate_hz: role.rate_hz(),
            source: None,
            estimator: None,
            stale_after_periods: None,
            compression: None,
            chunk_size_bytes: None,
            complementary: None,
            calibration: None,
            sim: None,
        };
        match role {
            Role::Sensor(sensor) => {
                table.source = Some(sensor.source);
                if sensor.source == Source::Sim {
                    table.sim = Some(SimTable {
                        scenario: sensor.sim.scenario.name(),
                        preset: sensor.sim.preset.name(),
                        seed: i64::try_from(sensor.sim.seed).unwrap_or(i64::MAX),
                        device_errors: sensor.sim.device_errors,
                    });
                }
            }
            Role::Fusion(fusion) => {
                // A hand-built table with neither form means the default; writing it empty
                // would not parse back.
                let c = &fusion.complementary;
                let empty = c.tau_s.is_none() && c.accel_vrw.is_none() && c.gyro_arw.is_none();
                table.complementary = (!empty).then_some(c);
                table.calibration = CalibrationTable::new(&fusion.calibration);
            }
            Role::Controller(controller) => table.estimator = Some(&controller.estimator),
            Role::Health(health) => table.stale_after_periods = Some(health.stale_after_periods),
            Role::Logger(logger) => {
                table.compression = Some(logger.compression);
                table.chunk_size_bytes =
                    Some(i64::try_from(logger.chunk_size_bytes).unwrap_or(i64::MAX));
            }
        }
        table
    }
}

impl Config {
    /// The configuration as TOML in the schema of `default.toml`, with every default written out.
    pub fn to_toml(&self) -> String {
        let file = File {
            prefix: &self.prefix,
            log_dir: self.log_dir.to_string_lossy().into_owned(),
            process: self
                .processes
                .iter()
                .map(|process| ProcessTable::new(&process.name, &process.role))
                .collect(),
        };
        // Strings, finite or non-finite floats, i64 and nested tables all have a TOML form, so
        // serialising this shape cannot fail.
        toml::to_string(&file).expect("a Config always has a TOML form")
    }
}

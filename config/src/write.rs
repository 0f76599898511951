//! Writing a [`Config`] back as TOML.
//!
//! Used to show the effective configuration (defaults filled in) and to hand a configuration to a
//! child process. The output is the same schema the parser reads, so `parse(to_toml())` gives back
//! an equal `Config`.

mod calibration_table;
mod source_table;

use serde::Serialize;

use crate::model::device_source::DeviceSource;
use crate::model::{
    BridgeSettings, ComplementarySettings, Compression, Config, ErrorStateSettings,
    EstimatorMethod, LnsSettings, NoiseSettings, PrefilterConfig, Role, Site, Source, Trigger,
    WireEncoding, ZenohMode,
};
use calibration_table::CalibrationTable;
use source_table::SourceTable;

/// The file's top level, in the order people expect to read it.
#[derive(Serialize)]
struct File<'a> {
    prefix: &'a str,
    log_dir: String,
    /// As resolved, so that the written file finds the program from wherever it is read.
    #[serde(skip_serializing_if = "Option::is_none")]
    polling_program: Option<String>,
    site: &'a Site,
    process: Vec<ProcessTable<'a>>,
}

/// A `[process.bridge]` table as written: the imports as patterns, not as resolved.
#[derive(Serialize)]
struct BridgeTable<'a> {
    mode: ZenohMode,
    listen: &'a [String],
    connect: &'a [String],
    export: &'a [String],
    import: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    remote_config: Option<String>,
    encoding: WireEncoding,
    #[serde(skip_serializing_if = "Option::is_none")]
    zenoh_config: Option<String>,
    queue_samples: i64,
}

impl<'a> BridgeTable<'a> {
    fn new(b: &'a BridgeSettings) -> Self {
        let path =
            |p: &Option<std::path::PathBuf>| p.as_ref().map(|p| p.to_string_lossy().into_owned());
        BridgeTable {
            mode: b.mode,
            listen: &b.listen,
            connect: &b.connect,
            export: &b.export,
            import: &b.import,
            remote_config: path(&b.remote_config),
            encoding: b.encoding,
            zenoh_config: path(&b.zenoh_config),
            queue_samples: i64::try_from(b.queue_samples).unwrap_or(i64::MAX),
        }
    }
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
    /// A controller's estimator name, or a fusion process's estimator tables.
    #[serde(skip_serializing_if = "Option::is_none")]
    estimator: Option<EstimatorKey<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    trigger: Option<Trigger>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stale_after_periods: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    compression: Option<Compression>,
    /// TOML integers are i64; a larger (hand-built) value saturates instead of failing.
    #[serde(skip_serializing_if = "Option::is_none")]
    chunk_size_bytes: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    address: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_radius_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    track_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ticks_per_rev: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    replay: Option<SourceTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    serial: Option<SourceTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    i2c: Option<SourceTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sim: Option<SimTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationTable<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    prefilter: Option<&'a PrefilterConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bridge: Option<BridgeTable<'a>>,
}

/// The `estimator` key, whose type depends on the process kind.
#[derive(Serialize)]
#[serde(untagged)]
enum EstimatorKey<'a> {
    Name(&'a str),
    Tables(Vec<EstimatorTable<'a>>),
}

/// One `[[process.estimator]]` table.
#[derive(Serialize)]
struct EstimatorTable<'a> {
    name: &'a str,
    kind: &'static str,
    rate_hz: f64,
    #[serde(flatten)]
    complementary: Option<ComplementarySettings>,
    #[serde(flatten)]
    noise: Option<&'a NoiseSettings>,
    #[serde(flatten)]
    error_state: Option<&'a ErrorStateSettings>,
    #[serde(flatten)]
    lns: Option<&'a LnsSettings>,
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
            trigger: None,
            stale_after_periods: None,
            compression: None,
            chunk_size_bytes: None,
            address: None,
            replay: None,
            serial: None,
            i2c: None,
            wheel_radius_m: None,
            track_m: None,
            ticks_per_rev: None,
            sim: None,
            calibration: None,
            prefilter: None,
            bridge: None,
        };
        match role {
            Role::Sensor(sensor) => {
                // The rate as written: the program's mean rate would not be its requirement.
                if let Some(polled) = &sensor.polled {
                    table.rate_hz = Some(polled.written_rate_hz);
                }
                table.source = Some(sensor.source);
                if let Some(wheels) = sensor.wheels {
                    table.wheel_radius_m = Some(wheels.wheel_radius_m);
                    table.track_m = Some(wheels.track_m);
                    table.ticks_per_rev = Some(wheels.ticks_per_rev);
                }
                let slot = match &sensor.device {
                    Some(DeviceSource::Replay(_)) => &mut table.replay,
                    Some(DeviceSource::Serial(_)) => &mut table.serial,
                    Some(DeviceSource::I2c(_)) => &mut table.i2c,
                    None => &mut None,
                };
                *slot = sensor.device.as_ref().map(SourceTable::new);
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
                let tables = fusion.estimators.iter().map(|e| {
                    let mut table = EstimatorTable {
                        name: &e.name,
                        kind: e.method.kind_name(),
                        rate_hz: e.rate_hz,
                        complementary: None,
                        noise: None,
                        error_state: None,
                        lns: None,
                    };
                    match &e.method {
                        EstimatorMethod::Complementary(c) => {
                            // A hand-built table with neither form means the default; written
                            // empty it would not parse back.
                            let empty =
                                c.tau_s.is_none() && c.accel_vrw.is_none() && c.gyro_arw.is_none();
                            table.complementary = Some(if empty {
                                ComplementarySettings {
                                    accel_gate_deg: c.accel_gate_deg,
                                    learn_gyro_bias: c.learn_gyro_bias,
                                    ..Default::default()
                                }
                            } else {
                                c.clone()
                            });
                        }
                        EstimatorMethod::GravityKf(n) | EstimatorMethod::Mekf(n) => {
                            table.noise = Some(n)
                        }
                        EstimatorMethod::Lns(l) => table.lns = Some(l),
                        EstimatorMethod::ErrorState(e) => table.error_state = Some(e),
                    }
                    table
                });
                table.estimator = Some(EstimatorKey::Tables(tables.collect()));
                table.calibration = CalibrationTable::new(&fusion.calibration);
                table.prefilter = (!fusion.prefilter.is_empty()).then_some(&fusion.prefilter);
            }
            Role::Controller(controller) => {
                table.estimator = Some(EstimatorKey::Name(&controller.estimator));
                table.trigger = Some(controller.trigger);
            }
            Role::Health(health) => table.stale_after_periods = Some(health.stale_after_periods),
            Role::Bridge(bridge) => table.bridge = Some(BridgeTable::new(bridge)),
            Role::Logger(logger) => {
                table.compression = Some(logger.compression);
                table.chunk_size_bytes =
                    Some(i64::try_from(logger.chunk_size_bytes).unwrap_or(i64::MAX));
            }
            Role::Foxglove(foxglove) => table.address = Some(foxglove.address.to_string()),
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
            polling_program: self
                .polling
                .as_ref()
                .map(|p| p.path.to_string_lossy().into_owned()),
            site: &self.site,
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

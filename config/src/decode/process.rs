//! Reading one `[[process]]` table.
//!
//! The `kind` decides which keys are allowed, so it is read first (after the name, which labels
//! every later error); then each kind's reader takes exactly its keys. A key that belongs to a
//! different kind is an error, not silently ignored: `rate_hz` on a logger would suggest a
//! setting that does nothing.

use toml::de::DeValue;
use toml::Spanned;

use crate::decode::document::Document;
use crate::decode::estimator::{decode_estimators, optional_positive, DecodedEstimator};
use crate::decode::fields::{with_article, Field, Result, Section};
use crate::decode::sim_source::{sim_settings, GNSS_RATE_HZ};
use crate::model::{
    Compression, ControllerSettings, FoxgloveSettings, FusionSettings, HealthSettings,
    LoggerSettings, Process, Role, SensorKind, SensorSettings, Source, Trigger,
    DEFAULT_STALE_AFTER_PERIODS, MIN_CHUNK_SIZE_BYTES,
};
use crate::rules::{is_valid_chunk_size, is_valid_name, NAME_RULE};

/// Most periods a publisher may be silent before it is stale: with the slowest rate that is
/// 1e15 s, and its nanoseconds still fit the clock's integers.
const MAX_STALE_AFTER_PERIODS: f64 = 1e6;

/// The kinds of process that are not sensors, in the order error messages list them after the
/// sensors.
const ROLE_KINDS: [&str; 6] = [
    "fusion",
    "controller",
    "health",
    "logger",
    "bridge",
    "foxglove",
];

/// Every accepted `kind`, in the order error messages list them: the sensors' names from the
/// registry, then the other roles.
pub(crate) fn kinds() -> Vec<&'static str> {
    SensorKind::ALL
        .iter()
        .map(|k| k.name())
        .chain(ROLE_KINDS)
        .collect()
}

const SENSOR_KEYS: &[&str] = &[
    "name", "kind", "rate_hz", "source", "sim", "replay", "serial", "i2c",
];
/// An odometry process's keys: a sensor's and the robot's wheel geometry.
const ODOMETRY_KEYS: &[&str] = &[
    "name",
    "kind",
    "rate_hz",
    "source",
    "sim",
    "replay",
    "serial",
    "i2c",
    "wheel_radius_m",
    "track_m",
    "ticks_per_rev",
];
const FUSION_KEYS: &[&str] = &[
    "name",
    "kind",
    "rate_hz",
    "estimator",
    "calibration",
    "prefilter",
];
const CONTROLLER_KEYS: &[&str] = &["name", "kind", "rate_hz", "estimator", "trigger"];
const HEALTH_KEYS: &[&str] = &["name", "kind", "rate_hz", "stale_after_periods"];
const LOGGER_KEYS: &[&str] = &["name", "kind", "compression", "chunk_size_bytes"];
const BRIDGE_KEYS: &[&str] = &["name", "kind", "bridge"];
const FOXGLOVE_KEYS: &[&str] = &["name", "kind", "address"];

/// A process as read, with the located fields the cross-process checks report on.
pub(crate) struct Decoded<'a> {
    pub process: Process,
    /// The `name` key, for duplicate-name errors.
    pub name: Field<'a>,
    /// A controller's `estimator` key, resolved once every process is known.
    pub estimator: Option<Field<'a>>,
    /// A fusion process's estimators, whose names must be unique across the file.
    pub estimators: Vec<DecodedEstimator<'a>>,
    /// A sensor's `rate_hz` key, which the polling program must meet.
    pub rate_hz: Option<Field<'a>>,
    /// Where a bridge's table is, for the checks that need every process.
    pub bridge: Option<crate::decode::bridge::Located>,
}

/// Reads `process[index]`.
pub(crate) fn decode<'a>(
    doc: Document<'a>,
    index: usize,
    value: &'a Spanned<DeValue<'a>>,
) -> Result<Decoded<'a>> {
    let DeValue::Table(table) = value.get_ref() else {
        return Err(doc.error(
            Some(doc.line_of(value.span().start)),
            format!("process[{index}]"),
            doc.snippet(value.span()),
            format!(
                "expected a table ([[process]]), found {}",
                with_article(value.get_ref().type_str())
            ),
        ));
    };
    let unnamed = Section::nested(doc, table, value.span(), format!("process[{index}]"));
    let (field, name) = unnamed.required_string("name", "for every process")?;
    if !is_valid_name(name) {
        return Err(field.error(&doc, format!("process name must be {NAME_RULE}")));
    }
    // From here on every key path shows the name too: `process[2] (imu).rate_hz`.
    let section = Section::nested(
        doc,
        table,
        value.span(),
        format!("process[{index}] ({name})"),
    );
    let (kind_field, kind) = section.required_string("kind", "for every process")?;
    let mut estimator = None;
    let mut estimators = Vec::new();
    let mut bridge = None;
    let role = if let Some(sensor) = SensorKind::from_name(kind) {
        Role::Sensor(sensor_settings(&section, sensor)?)
    } else {
        match kind {
            "fusion" => {
                let (settings, decoded) = fusion_settings(&section)?;
                estimators = decoded;
                Role::Fusion(settings)
            }
            "controller" => {
                let (settings, field) = controller_settings(&section)?;
                estimator = Some(field);
                Role::Controller(settings)
            }
            "health" => Role::Health(health_settings(&section)?),
            "logger" => Role::Logger(logger_settings(&section)?),
            "bridge" => {
                section.deny_unknown(BRIDGE_KEYS, &what("bridge"))?;
                let (settings, located) = crate::decode::bridge::decode(&section)?;
                bridge = located;
                Role::Bridge(settings)
            }
            "foxglove" => Role::Foxglove(foxglove_settings(&section)?),
            _ => {
                return Err(kind_field.error(
                    &doc,
                    format!(
                        "unknown kind `{kind}` (expected one of {})",
                        kinds().join(", ")
                    ),
                ))
            }
        }
    };
    let name_field = section.get("name").unwrap_or(field);
    let rate_hz = match role {
        Role::Sensor(_) => section.get("rate_hz"),
        _ => None,
    };
    Ok(Decoded {
        bridge,
        rate_hz,
        process: Process {
            name: name.to_string(),
            role,
        },
        name: name_field,
        estimator,
        estimators,
    })
}

/// "a process of kind imu", for messages.
fn what(kind: &str) -> String {
    format!("a process of kind {kind}")
}

/// The required `rate_hz`.
fn rate(section: &Section<'_>, kind: &str) -> Result<f64> {
    let (field, rate) = section.required_number("rate_hz", &format!("for {}", what(kind)))?;
    if !crate::limits::is_rate(rate) {
        return Err(field.error(&section.doc, crate::limits::rate_rule()));
    }
    Ok(rate)
}

fn sensor_settings(section: &Section<'_>, kind: SensorKind) -> Result<SensorSettings> {
    let keys = match kind {
        SensorKind::Odometry => ODOMETRY_KEYS,
        _ => SENSOR_KEYS,
    };
    section.deny_unknown(keys, &what(kind.name()))?;
    let wheels = match kind {
        SensorKind::Odometry => Some(wheels(section)?),
        _ => None,
    };
    let rate_hz = rate(section, kind.name())?;
    let (field, name) = section.required_string("source", &format!("for {}", what(kind.name())))?;
    let Some(source) = Source::from_name(name) else {
        let names: Vec<&str> = Source::all().iter().map(Source::name).collect();
        return Err(field.error(
            &section.doc,
            format!("unknown source `{name}` (expected {})", names.join(", ")),
        ));
    };
    let device = crate::decode::device_source::decode(section, kind, source, &field)?;
    let sim = sim_settings(section, kind)?;
    if source != Source::Sim {
        if let Some(field) = section.get("sim") {
            return Err(field.error(&section.doc, "a sim table needs source = \"sim\""));
        }
    }
    if source == Source::Sim && kind == SensorKind::Gnss && !GNSS_RATE_HZ.contains(&rate_hz) {
        let field = section.get("rate_hz").expect("rate_hz was read");
        return Err(field.error(&section.doc, "a simulated GNSS receiver runs at 1 to 10 Hz"));
    }
    Ok(SensorSettings {
        kind,
        rate_hz,
        source,
        device,
        sim,
        polled: None,
        wheels,
    })
}

/// An odometry process's wheel geometry; absent keys keep the defaults
/// ([`shmfusion_formats::Wheels::default`]).
fn wheels(section: &Section<'_>) -> Result<shmfusion_formats::Wheels> {
    let mut wheels = shmfusion_formats::Wheels::default();
    let metres = "must be a positive number of metres";
    if let Some(r) = optional_positive(section, "wheel_radius_m", metres)? {
        wheels.wheel_radius_m = r;
    }
    if let Some(t) = optional_positive(section, "track_m", metres)? {
        wheels.track_m = t;
    }
    if let Some((field, ticks)) = section.integer("ticks_per_rev")? {
        wheels.ticks_per_rev = u32::try_from(ticks)
            .ok()
            .filter(|t| *t > 0)
            .ok_or_else(|| {
                field.error(
                    &section.doc,
                    "must be a whole number of encoder counts per revolution, 1 to 4294967295",
                )
            })?;
    }
    Ok(wheels)
}

fn fusion_settings<'a>(
    section: &Section<'a>,
) -> Result<(FusionSettings, Vec<DecodedEstimator<'a>>)> {
    section.deny_unknown(FUSION_KEYS, &what("fusion"))?;
    let rate_hz = rate(section, "fusion")?;
    let estimators = decode_estimators(section, rate_hz)?;
    let calibration = match section.table("calibration")? {
        Some(table) => crate::decode::calibration::calibration_settings(&table)?,
        None => Default::default(),
    };
    let prefilter = match section.table("prefilter")? {
        Some(table) => crate::decode::prefilter::prefilter_settings(&table)?,
        None => Default::default(),
    };
    let settings = FusionSettings {
        rate_hz,
        calibration,
        prefilter,
        estimators: estimators.iter().map(|e| e.settings.clone()).collect(),
    };
    Ok((settings, estimators))
}

fn controller_settings<'a>(section: &Section<'a>) -> Result<(ControllerSettings, Field<'a>)> {
    section.deny_unknown(CONTROLLER_KEYS, &what("controller"))?;
    let rate_hz = rate(section, "controller")?;
    let (field, estimator) = section.required_string(
        "estimator",
        "for a process of kind controller (the name of a fusion process)",
    )?;
    let trigger = match section.string("trigger")? {
        None => Trigger::default(),
        Some((field, name)) => Trigger::from_name(name).ok_or_else(|| {
            field.error(
                &section.doc,
                format!("unknown trigger `{name}` (expected state or rate)"),
            )
        })?,
    };
    let settings = ControllerSettings {
        rate_hz,
        estimator: estimator.to_string(),
        trigger,
    };
    Ok((settings, field))
}

fn health_settings(section: &Section<'_>) -> Result<HealthSettings> {
    section.deny_unknown(HEALTH_KEYS, &what("health"))?;
    let rate_hz = rate(section, "health")?;
    let stale_after_periods = optional_positive(
        section,
        "stale_after_periods",
        "must be a positive number of periods",
    )?
    .unwrap_or(DEFAULT_STALE_AFTER_PERIODS);
    if stale_after_periods > MAX_STALE_AFTER_PERIODS {
        let field = section.get("stale_after_periods").expect("it was read");
        return Err(field.error(
            &section.doc,
            format!("at most {MAX_STALE_AFTER_PERIODS:e} periods"),
        ));
    }
    Ok(HealthSettings {
        rate_hz,
        stale_after_periods,
    })
}

fn foxglove_settings(section: &Section<'_>) -> Result<FoxgloveSettings> {
    section.deny_unknown(FOXGLOVE_KEYS, &what("foxglove"))?;
    let mut settings = FoxgloveSettings::default();
    if let Some((field, address)) = section.string("address")? {
        settings.address = address.parse().map_err(|_| {
            field.error(
                &section.doc,
                "expected an IP address and port, such as \"127.0.0.1:8765\" (this machine only) \
                 or \"0.0.0.0:8765\" (every network)",
            )
        })?;
    }
    Ok(settings)
}

fn logger_settings(section: &Section<'_>) -> Result<LoggerSettings> {
    section.deny_unknown(LOGGER_KEYS, &what("logger"))?;
    let mut settings = LoggerSettings::default();
    if let Some((field, name)) = section.string("compression")? {
        let Some(compression) = Compression::from_name(name) else {
            return Err(field.error(
                &section.doc,
                format!("unknown compression `{name}` (expected zstd, lz4 or none)"),
            ));
        };
        settings.compression = compression;
    }
    if let Some((field, bytes)) = section.integer("chunk_size_bytes")? {
        if !is_valid_chunk_size(bytes) {
            return Err(field.error(
                &section.doc,
                format!(
                    "chunk size must be from {MIN_CHUNK_SIZE_BYTES} bytes to {} (what a log \
                     reader takes)",
                    shmfusion_formats::mcap_log::MAX_CHUNK_BYTES
                ),
            ));
        }
        // is_valid_chunk_size guarantees a positive value.
        settings.chunk_size_bytes = bytes.unsigned_abs();
    }
    Ok(settings)
}

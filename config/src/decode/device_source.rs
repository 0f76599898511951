//! Reading a sensor process's source table (`[process.replay]`, `[process.serial]`,
//! `[process.i2c]`) into its [`DeviceSource`]; which table and which sensors each source
//! accepts: [`crate::device_source`].

use std::path::PathBuf;

use crate::decode::fields::{Field, Result, Section};
use crate::model::device_source::{
    DeviceScale, DeviceSource, I2cDevice, I2cSettings, ReplayFormat, ReplaySettings, ReplayTiming,
    SerialFormat, SerialSettings, BAUD_RATES, DEFAULT_BAUD, DEFAULT_FAST_RATE_HZ,
};
use crate::model::{SensorKind, Source};
use crate::rules::is_positive;

/// The table name of every non-simulated source.
pub(crate) const SOURCE_TABLES: [&str; 3] = ["replay", "serial", "i2c"];

const REPLAY_KEYS: &[&str] = &[
    "path",
    "format",
    "timing",
    "fast_rate_hz",
    "process",
    "wait_for_subscribers",
    "accel_lsb_per_m_s2",
    "gyro_lsb_per_deg_s",
    "mag_lsb_per_ut",
    "time_unit_s",
];
const SERIAL_KEYS: &[&str] = &[
    "path",
    "baud",
    "format",
    "accel_lsb_per_m_s2",
    "gyro_lsb_per_deg_s",
    "mag_lsb_per_ut",
    "time_unit_s",
];
const I2C_KEYS: &[&str] = &["bus", "device", "address"];
const SCALE_KEYS: [&str; 4] = [
    "accel_lsb_per_m_s2",
    "gyro_lsb_per_deg_s",
    "mag_lsb_per_ut",
    "time_unit_s",
];

/// Reads the source table of `source` from a sensor process's `section`; `None` for `sim`.
/// `source_field` is the `source` key, which errors about a missing table point at.
pub(crate) fn decode(
    section: &Section<'_>,
    kind: SensorKind,
    source: Source,
    source_field: &Field<'_>,
) -> Result<Option<DeviceSource>> {
    let wanted = match source {
        Source::Sim => None,
        Source::Replay => Some("replay"),
        Source::Serial => Some("serial"),
        Source::I2c => Some("i2c"),
    };
    for table in SOURCE_TABLES {
        if Some(table) != wanted {
            if let Some(field) = section.get(table) {
                return Err(field.error(
                    &section.doc,
                    format!(
                        "a [process.{table}] table belongs to source = \"{table}\", but this \
                         process has source = \"{}\"",
                        source.name()
                    ),
                ));
            }
        }
    }
    let Some(wanted) = wanted else {
        return Ok(None);
    };
    let Some(table) = section.table(wanted)? else {
        return Err(source_field.error(
            &section.doc,
            format!("source = \"{wanted}\" needs a [process.{wanted}] table"),
        ));
    };
    Ok(Some(match source {
        Source::Replay => DeviceSource::Replay(replay(&table, kind)?),
        Source::Serial => DeviceSource::Serial(serial(&table, kind)?),
        Source::I2c => DeviceSource::I2c(i2c(&table, kind)?),
        Source::Sim => unreachable!("sim has no table"),
    }))
}

/// "for the replay source", for messages.
fn what(table: &str) -> String {
    format!("the {table} source table")
}

/// A required, non-empty path.
fn path(table: &Section<'_>, name: &str, example: &str) -> Result<PathBuf> {
    let (field, text) = table.required_string(name, &format!("(e.g. {name} = \"{example}\")"))?;
    if text.trim().is_empty() {
        return Err(field.error(&table.doc, "must not be empty"));
    }
    Ok(PathBuf::from(text))
}

/// The scale factors of the device line; refused unless the format is `device`.
fn scale(table: &Section<'_>, format: &str) -> Result<Option<DeviceScale>> {
    if format != "device" {
        if let Some(field) = SCALE_KEYS.iter().find_map(|k| table.get(k)) {
            return Err(field.error(
                &table.doc,
                format!("scale factors apply to format = \"device\" only, not \"{format}\""),
            ));
        }
        return Ok(None);
    }
    let mut scale = DeviceScale::default();
    let targets = [
        &mut scale.accel_lsb_per_m_s2,
        &mut scale.gyro_lsb_per_deg_s,
        &mut scale.mag_lsb_per_ut,
        &mut scale.time_unit_s,
    ];
    for (name, target) in SCALE_KEYS.iter().zip(targets) {
        if let Some((field, x)) = table.number(name)? {
            if !is_positive(x) {
                return Err(field.error(&table.doc, "scale factor must be a positive number"));
            }
            *target = x;
        }
    }
    Ok(Some(scale))
}

/// The sensor kinds a format can feed, and the error when `kind` is not one of them.
fn check_kind(
    field: &Field<'_>,
    table: &Section<'_>,
    kind: SensorKind,
    allowed: &[SensorKind],
    what: &str,
) -> Result<()> {
    if allowed.contains(&kind) {
        return Ok(());
    }
    let names: Vec<&str> = allowed.iter().map(|k| k.name()).collect();
    Err(field.error(
        &table.doc,
        format!(
            "{what} holds no {} data (it feeds processes of kind {})",
            kind.name(),
            names.join(" or ")
        ),
    ))
}

fn replay(table: &Section<'_>, kind: SensorKind) -> Result<ReplaySettings> {
    table.deny_unknown(REPLAY_KEYS, &what("replay"))?;
    let path = path(table, "path", "../shared/data/xio-fusion/sensor_data.csv")?;
    let path_field = table.get("path").expect("path was read");
    let (field, name) = table.required_string("format", "(xio, device or mcap)")?;
    let inertial = [SensorKind::Imu, SensorKind::Magnetometer];
    let format = match name {
        "xio" => {
            check_kind(&field, table, kind, &inertial, "an x-io recording")?;
            scale(table, name)?;
            ReplayFormat::Xio
        }
        "device" => {
            check_kind(&field, table, kind, &inertial, "a device-line recording")?;
            ReplayFormat::Device(scale(table, name)?.unwrap_or_default())
        }
        "mcap" => {
            scale(table, name)?;
            ReplayFormat::Mcap
        }
        _ => {
            return Err(field.error(
                &table.doc,
                format!("unknown format `{name}` (expected xio, device or mcap)"),
            ))
        }
    };
    let fast_rate = match table.number("fast_rate_hz")? {
        Some((field, x)) if !crate::limits::is_rate(x) => {
            return Err(field.error(&table.doc, crate::limits::rate_rule()))
        }
        Some((field, x)) => Some((field, x)),
        None => None,
    };
    let timing = match table.string("timing")? {
        None | Some((_, "original")) => {
            if let Some((field, _)) = fast_rate {
                return Err(
                    field.error(&table.doc, "fast_rate_hz applies to timing = \"fast\" only")
                );
            }
            ReplayTiming::Original
        }
        Some((_, "fast")) => ReplayTiming::Fast {
            rate_hz: fast_rate.map_or(DEFAULT_FAST_RATE_HZ, |(_, x)| x),
        },
        Some((field, other)) => {
            return Err(field.error(
                &table.doc,
                format!("unknown timing `{other}` (expected original or fast)"),
            ))
        }
    };
    let process = match table.string("process")? {
        Some((field, _)) if !matches!(format, ReplayFormat::Mcap) => {
            return Err(field.error(&table.doc, "process applies to format = \"mcap\" only"))
        }
        Some((field, name)) if !crate::rules::is_valid_name(name) => {
            return Err(field.error(
                &table.doc,
                format!("process name must be {}", crate::rules::NAME_RULE),
            ))
        }
        found => found.map(|(_, name)| name.to_string()),
    };
    let wait_for_subscribers = match table.integer("wait_for_subscribers")? {
        None => 0,
        Some((field, n)) => u32::try_from(n)
            .ok()
            .filter(|n| *n <= 16)
            .ok_or_else(|| field.error(&table.doc, "must be a count from 0 to 16"))?,
    };
    // Checked last, so that a mistake in the table is reported first.
    let resolved = table.doc.resolve(&path.to_string_lossy());
    let path = std::path::absolute(&resolved).unwrap_or(resolved);
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_file() => {}
        Ok(_) => {
            return Err(path_field.error(&table.doc, format!("{} is not a file", path.display())))
        }
        Err(e) => {
            return Err(path_field.error(
                &table.doc,
                format!(
                    "cannot read the recording {}: {e} (a relative path is taken from the \
                     configuration file's directory)",
                    path.display()
                ),
            ))
        }
    }
    Ok(ReplaySettings {
        path,
        format,
        timing,
        process,
        wait_for_subscribers,
    })
}

fn serial(table: &Section<'_>, kind: SensorKind) -> Result<SerialSettings> {
    table.deny_unknown(SERIAL_KEYS, &what("serial"))?;
    let path = path(table, "path", "/dev/ttyUSB0")?;
    let baud = match table.integer("baud")? {
        None => DEFAULT_BAUD,
        Some((field, n)) => u32::try_from(n)
            .ok()
            .filter(|n| BAUD_RATES.contains(n))
            .ok_or_else(|| {
                let rates: Vec<String> = BAUD_RATES.iter().map(u32::to_string).collect();
                field.error(
                    &table.doc,
                    format!("not a baud rate a tty supports ({})", rates.join(", ")),
                )
            })?,
    };
    let (field, name) = table.required_string("format", "(device, nmea or encoders)")?;
    let format = match name {
        "device" => {
            check_kind(
                &field,
                table,
                kind,
                &[SensorKind::Imu, SensorKind::Magnetometer],
                "the device line",
            )?;
            SerialFormat::Device(scale(table, name)?.unwrap_or_default())
        }
        "nmea" => {
            check_kind(&field, table, kind, &[SensorKind::Gnss], "NMEA")?;
            scale(table, name)?;
            SerialFormat::Nmea
        }
        "encoders" => {
            check_kind(
                &field,
                table,
                kind,
                &[SensorKind::Odometry],
                "an encoder line",
            )?;
            scale(table, name)?;
            SerialFormat::Encoders
        }
        _ => {
            return Err(field.error(
                &table.doc,
                format!("unknown format `{name}` (expected device, nmea or encoders)"),
            ))
        }
    };
    Ok(SerialSettings { path, baud, format })
}

fn i2c(table: &Section<'_>, kind: SensorKind) -> Result<I2cSettings> {
    table.deny_unknown(I2C_KEYS, &what("i2c"))?;
    let bus = path(table, "bus", "/dev/i2c-1")?;
    let (field, name) = table.required_string("device", "(mpu6050, hmc5883l or bme280)")?;
    let Some(device) = I2cDevice::all().into_iter().find(|d| d.name() == name) else {
        return Err(field.error(
            &table.doc,
            format!("unknown device `{name}` (expected mpu6050, hmc5883l or bme280)"),
        ));
    };
    if device.kind() != kind {
        return Err(field.error(
            &table.doc,
            format!(
                "{name} is a {} sensor, not {}",
                device.kind().name(),
                kind.name()
            ),
        ));
    }
    let address = match table.integer("address")? {
        None => device.default_address(),
        // 0x00-0x07 and 0x78-0x7f are reserved by the I2C specification.
        Some((field, a)) => u8::try_from(a)
            .ok()
            .filter(|a| (0x08..=0x77).contains(a))
            .ok_or_else(|| field.error(&table.doc, "not a 7-bit device address (0x08 to 0x77)"))?,
    };
    Ok(I2cSettings {
        bus,
        device,
        address,
    })
}

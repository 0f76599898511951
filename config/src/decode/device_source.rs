//! The settings of the non-simulated sources of a sensor driver: `[process.replay]`,
//! `[process.serial]` and `[process.i2c]`, one table per source, required when `source` names
//! it and refused when it does not (a `[process.serial]` under `source = "replay"` would be a
//! setting that does nothing).
//!
//! Each source accepts only the sensors it can feed: an x-io recording holds gyro, accelerometer
//! and magnetometer, so an `imu` or a `magnetometer` process may replay it (each process opens
//! the file and publishes its own part); an MCAP log holds every kind; a serial device line feeds
//! `imu` and `magnetometer`, NMEA feeds `gnss`; each I2C device is one kind of sensor.

use std::path::PathBuf;

use serde::Serialize;
pub use shmfusion_formats::DeviceScale;

use crate::decode::fields::{Field, Result, Section};
use crate::model::{SensorKind, Source};
use crate::validate::is_positive;

/// Pace of "fast" replay when `fast_rate_hz` is absent: 20 times the x-io recording's 100 Hz,
/// which every subscriber drains without loss (its 512-sample queue holds a quarter second).
pub const DEFAULT_FAST_RATE_HZ: f64 = 2000.0;

/// Baud rate of a serial source when `baud` is absent.
pub const DEFAULT_BAUD: u32 = 115_200;

/// Baud rates a tty accepts (termios has a constant for each).
pub const BAUD_RATES: [u32; 13] = [
    1200, 2400, 4800, 9600, 19_200, 38_400, 57_600, 115_200, 230_400, 460_800, 500_000, 921_600,
    1_000_000,
];

/// A non-simulated source with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum DeviceSource {
    Replay(ReplaySettings),
    Serial(SerialSettings),
    I2c(I2cSettings),
}

/// `[process.replay]`: publish a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySettings {
    /// The file, absolute: a relative path in the configuration is taken from the
    /// configuration file's directory (like `polling_program`), and the file must exist when
    /// the configuration is read.
    pub path: PathBuf,
    pub format: ReplayFormat,
    pub timing: ReplayTiming,
    /// For MCAP logs: replay only the samples this logged process published (its name). All
    /// samples of the sensor kind when absent.
    pub process: Option<String>,
    /// Subscribers to wait for before the first sample, so that none of them misses the start.
    pub wait_for_subscribers: u32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReplayFormat {
    Xio,
    Device(DeviceScale),
    Mcap,
}

impl ReplayFormat {
    pub fn name(&self) -> &'static str {
        match self {
            ReplayFormat::Xio => "xio",
            ReplayFormat::Device(_) => "device",
            ReplayFormat::Mcap => "mcap",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReplayTiming {
    /// Each sample at its recorded time relative to the first.
    Original,
    /// One sample after the other at `rate_hz`, regardless of the recorded times (which the
    /// samples keep).
    Fast { rate_hz: f64 },
}

/// `[process.serial]`: a device on a tty.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialSettings {
    /// The tty, e.g. `/dev/ttyUSB0`.
    pub path: PathBuf,
    pub baud: u32,
    pub format: SerialFormat,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SerialFormat {
    /// The dissertation's device line.
    Device(DeviceScale),
    /// NMEA 0183 from a GNSS receiver.
    Nmea,
    /// A wheel-encoder board's `$ODO,<t_ms>,<left>,<right>` lines, read with the sensor's
    /// wheel geometry.
    Encoders,
}

impl SerialFormat {
    pub fn name(&self) -> &'static str {
        match self {
            SerialFormat::Device(_) => "device",
            SerialFormat::Nmea => "nmea",
            SerialFormat::Encoders => "encoders",
        }
    }
}

/// `[process.i2c]`: a chip on a Linux i2c-dev bus.
#[derive(Debug, Clone, PartialEq)]
pub struct I2cSettings {
    /// The bus, e.g. `/dev/i2c-1`.
    pub bus: PathBuf,
    pub device: I2cDevice,
    /// 7-bit address.
    pub address: u8,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum I2cDevice {
    /// InvenSense MPU-6050: accelerometer, gyro, temperature (kind imu).
    Mpu6050,
    /// Honeywell HMC5883L magnetometer (kind magnetometer).
    Hmc5883l,
    /// Bosch BME280: temperature, pressure, humidity (kind climate).
    Bme280,
}

impl I2cDevice {
    pub fn name(&self) -> &'static str {
        match self {
            I2cDevice::Mpu6050 => "mpu6050",
            I2cDevice::Hmc5883l => "hmc5883l",
            I2cDevice::Bme280 => "bme280",
        }
    }

    pub fn all() -> [I2cDevice; 3] {
        [I2cDevice::Mpu6050, I2cDevice::Hmc5883l, I2cDevice::Bme280]
    }

    /// The sensor kind the chip is.
    pub fn kind(&self) -> SensorKind {
        match self {
            I2cDevice::Mpu6050 => SensorKind::Imu,
            I2cDevice::Hmc5883l => SensorKind::Magnetometer,
            I2cDevice::Bme280 => SensorKind::Climate,
        }
    }

    /// The chip's address with its address pin low (MPU-6050 AD0, BME280 SDO); HMC5883L has one.
    pub fn default_address(&self) -> u8 {
        match self {
            I2cDevice::Mpu6050 => 0x68,
            I2cDevice::Hmc5883l => 0x1e,
            I2cDevice::Bme280 => 0x76,
        }
    }
}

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
        Some((field, name)) if !crate::validate::is_valid_name(name) => {
            return Err(field.error(
                &table.doc,
                format!("process name must be {}", crate::validate::NAME_RULE),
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

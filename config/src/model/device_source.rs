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

use super::kind::SensorKind;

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

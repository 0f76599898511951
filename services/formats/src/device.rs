//! The dissertation's device line (§6, fig. 6.21): `Ax,Ay,Az,Gx,Gy,Gz,Mx,My,Mz,time`, ASCII,
//! one line per iteration of the board's loop, raw integer codes of the MPU-6050 (accelerometer,
//! gyro) and the HMC5883L (magnetometer), then the iteration's start time.
//!
//! The codes are divided by configured scale factors (LSB per unit), nothing more: calibration
//! (bias, scale error, misalignment, hard and soft iron) belongs to the fusion daemon.
//!
//! # Axes
//! The board's axes are the dissertation's body frame (x right, y forward, z up; see
//! `shm_types`), so a line's (x, y, z) becomes FLU as (y, −x, z) for all three sensors.
//!
//! # Time
//! The dissertation does not state the time unit; an Arduino loop's `millis()` is the usual
//! source, hence the default of 1 ms. The device counter may start anywhere: replay uses only
//! differences.

use std::collections::VecDeque;

use shm_types::{ImuSample, MagSample};

use crate::error::LineError;
use crate::fields::Fields;
use crate::record::{header_at, seconds_to_ns, SensorSample};
use crate::text_file::LineFormat;

/// The fields of a device line.
pub const COLUMNS: [&str; 10] = ["Ax", "Ay", "Az", "Gx", "Gy", "Gz", "Mx", "My", "Mz", "time"];

/// Scale factors of the device line's raw codes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceScale {
    /// Accelerometer codes per m/s². MPU-6050 at ±2 g: 16384 LSB/g = 1670.7 LSB/(m/s²); the
    /// dissertation's calibrations found 1664–1702.
    pub accel_lsb_per_m_s2: f64,
    /// Gyro codes per °/s. MPU-6050 at ±250 °/s: 131.
    pub gyro_lsb_per_deg_s: f64,
    /// Magnetometer codes per µT. HMC5883L at its default gain (±1.3 Ga): 1090 LSB/Ga = 10.9.
    pub mag_lsb_per_ut: f64,
    /// Seconds per count of the `time` field.
    pub time_unit_s: f64,
}

impl Default for DeviceScale {
    fn default() -> Self {
        DeviceScale {
            accel_lsb_per_m_s2: 16384.0 / crate::xio::STANDARD_GRAVITY,
            gyro_lsb_per_deg_s: 131.0,
            mag_lsb_per_ut: 10.9,
            time_unit_s: 1e-3,
        }
    }
}

/// One device line in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceReading {
    pub imu: ImuSample,
    pub mag: MagSample,
}

/// Dissertation frame (x right, y forward, z up) to FLU.
fn to_flu([x, y, z]: [f64; 3]) -> [f64; 3] {
    [y, -x, z]
}

/// Parses one device line; the samples' `sample_ns` is the line's time field.
pub fn parse_line(line: &str, scale: &DeviceScale) -> Result<DeviceReading, LineError> {
    let fields = Fields::split(line, &COLUMNS)?;
    let mut codes = [0.0; 9];
    for (i, code) in codes.iter_mut().enumerate() {
        let raw = fields.integer(i)?;
        // The sensors deliver 16-bit codes; more than 32 bits is a corrupted line.
        if raw.unsigned_abs() > u32::MAX as u64 {
            return Err(fields.error(i, format!("code {raw} out of range")));
        }
        *code = raw as f64;
    }
    let time = fields.number(9)?;
    let sample_ns = seconds_to_ns(time * scale.time_unit_s)
        .ok_or_else(|| fields.error(9, format!("not a sample time: {time}")))?;
    let accel = [codes[0], codes[1], codes[2]].map(|c| c / scale.accel_lsb_per_m_s2);
    let gyro = [codes[3], codes[4], codes[5]].map(|c| (c / scale.gyro_lsb_per_deg_s).to_radians());
    let field = [codes[6], codes[7], codes[8]].map(|c| c / scale.mag_lsb_per_ut);
    Ok(DeviceReading {
        imu: ImuSample {
            header: header_at(sample_ns),
            specific_force_m_s2: to_flu(accel),
            angular_rate_rad_s: to_flu(gyro),
            temperature_c: f64::NAN,
        },
        mag: MagSample {
            header: header_at(sample_ns),
            field_ut: to_flu(field),
        },
    })
}

/// Whether `line` is a device line or the line of its column names.
pub fn is_device_line(line: &str) -> bool {
    is_column_names(line) || parse_line(line, &DeviceScale::default()).is_ok()
}

/// The column names a recorded serial capture may start with (`Ax,Ay,...`).
fn is_column_names(line: &str) -> bool {
    line.trim_start().starts_with("Ax")
}

/// Reads device lines from a file.
#[derive(Debug)]
pub struct DeviceFormat {
    pub scale: DeviceScale,
}

impl LineFormat for DeviceFormat {
    fn parse(&mut self, line: &str, out: &mut VecDeque<SensorSample>) -> Result<(), LineError> {
        // A recorded serial capture may start with the board's banner or the column names.
        if is_column_names(line) {
            return Ok(());
        }
        let reading = parse_line(line, &self.scale)?;
        out.push_back(SensorSample::Imu(reading.imu));
        out.push_back(SensorSample::Magnetometer(reading.mag));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_become_si_units_in_flu() {
        let scale = DeviceScale::default();
        // Level and at rest: +1 g on z, nothing on x, y; 131 LSB = 1 °/s about the board's x.
        let r = parse_line("0,0,16384,131,0,-262,109,218,-436,12345", &scale).unwrap();
        assert_eq!(r.imu.header.sample_ns, 12_345_000_000);
        assert!((r.imu.specific_force_m_s2[2] - 9.80665).abs() < 1e-12);
        let deg = 1f64.to_radians();
        // board x (right) is FLU -y; board z stays z.
        assert_eq!(r.imu.angular_rate_rad_s[0], 0.0);
        assert!((r.imu.angular_rate_rad_s[1] + deg).abs() < 1e-15);
        assert!((r.imu.angular_rate_rad_s[2] + 2.0 * deg).abs() < 1e-15);
        // mag: board (10, 20, -40) µT → FLU (20, -10, -40).
        let f = r.mag.field_ut;
        assert!((f[0] - 20.0).abs() < 1e-12 && (f[1] + 10.0).abs() < 1e-12);
        assert!((f[2] + 40.0).abs() < 1e-12);
    }

    #[test]
    fn bad_lines_say_which_field() {
        let scale = DeviceScale::default();
        let e = parse_line("1,2,3,4,5,6,7,8,9", &scale).unwrap_err();
        assert!(e.message.contains("expected 10"), "{e}");
        let e = parse_line("1,2,3,4,5,6.5,7,8,9,10", &scale).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("Gz (field 6)"));
        let e = parse_line("1,2,3,4,5,6,7,8,9,-3", &scale).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("time (field 10)"));
        let e = parse_line("99999999999,2,3,4,5,6,7,8,9,1", &scale).unwrap_err();
        assert!(e.message.contains("out of range"), "{e}");
    }
}

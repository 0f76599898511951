//! x-io Technologies' CSV format, as in the example data of their Fusion AHRS library:
//! `Time (s),Gyroscope X/Y/Z (deg/s),Accelerometer X/Y/Z (g),Magnetometer X/Y/Z (uT)`.
//!
//! # Axes
//! x-io's sensor axes are right-handed with z up: at rest and level the accelerometer reads
//! (0, 0, +1 g), which is the specific force, exactly shmfusion's sign convention. Fusion's earth
//! frame is NWU (x north, y west, z up), so with zero heading the sensor's x points forward and
//! its y to the left: x-io's body frame **is** FLU and the axes are taken over unchanged
//! (only the units change). The magnetometer agrees: in the northern hemisphere the recorded
//! field has a positive x and a negative (downward) z component at rest.
//!
//! # Units
//! deg/s → rad/s, g → m/s² (standard gravity 9.80665 m/s², x-io's unit), µT stays µT. The file
//! has no temperature, so `temperature_c` is NaN ("not measured").

use std::collections::VecDeque;

use shm_types::{ImuSample, MagSample};

use crate::error::{LineError, Problem};
use crate::fields::Fields;
use crate::record::{header_at, seconds_to_ns, SensorSample};
use crate::text_file::LineFormat;

/// Standard gravity, the m/s² of one x-io "g".
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The header line, column by column.
pub const COLUMNS: [&str; 10] = [
    "Time (s)",
    "Gyroscope X (deg/s)",
    "Gyroscope Y (deg/s)",
    "Gyroscope Z (deg/s)",
    "Accelerometer X (g)",
    "Accelerometer Y (g)",
    "Accelerometer Z (g)",
    "Magnetometer X (uT)",
    "Magnetometer Y (uT)",
    "Magnetometer Z (uT)",
];

/// Reads x-io CSV lines; the first line must be the header.
#[derive(Debug, Default)]
pub struct XioFormat {
    header_seen: bool,
    /// The first line was not the header: not an x-io file, nothing more is read.
    wrong_header: bool,
}

impl LineFormat for XioFormat {
    fn parse(&mut self, line: &str, out: &mut VecDeque<SensorSample>) -> Result<(), LineError> {
        if !self.header_seen {
            self.wrong_header = true;
            check_header(line)?;
            self.wrong_header = false;
            self.header_seen = true;
            return Ok(());
        }
        let (imu, mag) = parse_row(line)?;
        out.push_back(SensorSample::Imu(imu));
        out.push_back(SensorSample::Magnetometer(mag));
        Ok(())
    }

    fn gave_up(&self) -> bool {
        self.wrong_header
    }
}

/// Whether `line` is x-io's header line.
pub fn is_header(line: &str) -> bool {
    line.trim_start_matches('\u{feff}')
        .split(',')
        .map(str::trim)
        .eq(COLUMNS)
}

fn check_header(line: &str) -> Result<(), LineError> {
    if !is_header(line) {
        return Err(LineError::line(
            Problem::Format,
            format!(
                "not an x-io sensor CSV: the first line is {}, not the header `{}`",
                crate::error::quote(line, 40),
                COLUMNS.join(",")
            ),
        ));
    }
    Ok(())
}

/// One data row written for an IMU sample and the magnetometer field (µT) of the same instant:
/// what [`parse_row`] reads back (numbers in Rust's shortest round-trip form).
pub fn format_row(imu: &ImuSample, field_ut: [f64; 3]) -> String {
    let w = imu.angular_rate_rad_s.map(f64::to_degrees);
    let f = imu.specific_force_m_s2.map(|x| x / STANDARD_GRAVITY);
    let t_s = imu.header.sample_ns as f64 * 1e-9;
    let values = [t_s, w[0], w[1], w[2], f[0], f[1], f[2]]
        .into_iter()
        .chain(field_ut);
    values.map(|v| v.to_string()).collect::<Vec<_>>().join(",")
}

/// One data row: the IMU sample and the magnetometer sample of the same instant.
pub fn parse_row(line: &str) -> Result<(ImuSample, MagSample), LineError> {
    let fields = Fields::split(line, &COLUMNS)?;
    let t_s = fields.number(0)?;
    let sample_ns =
        seconds_to_ns(t_s).ok_or_else(|| fields.error(0, format!("not a sample time: {t_s} s")))?;
    let mut values = [0.0; 9];
    for (i, value) in values.iter_mut().enumerate() {
        *value = fields.number(i + 1)?;
    }
    let imu = ImuSample {
        header: header_at(sample_ns),
        specific_force_m_s2: [
            values[3] * STANDARD_GRAVITY,
            values[4] * STANDARD_GRAVITY,
            values[5] * STANDARD_GRAVITY,
        ],
        angular_rate_rad_s: [
            values[0].to_radians(),
            values[1].to_radians(),
            values[2].to_radians(),
        ],
        temperature_c: f64::NAN,
    };
    let mag = MagSample {
        header: header_at(sample_ns),
        field_ut: [values[6], values[7], values[8]],
    };
    Ok((imu, mag))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_row_of_the_example_file() {
        let (imu, mag) = parse_row(
            "0.010078907,0.01654156,-0.3308571,0.04700107,0.001496836,-0.01803474,0.9990417,\
             15.30666,-0.3084283,-41.06782",
        )
        .unwrap();
        assert_eq!(imu.header.sample_ns, 10_078_907);
        assert_eq!(mag.header.sample_ns, 10_078_907);
        assert!((imu.specific_force_m_s2[2] - 0.9990417 * 9.80665).abs() < 1e-12);
        assert!((imu.angular_rate_rad_s[1] - (-0.3308571f64).to_radians()).abs() < 1e-15);
        assert!(imu.temperature_c.is_nan());
        assert_eq!(mag.field_ut, [15.30666, -0.3084283, -41.06782]);
    }

    #[test]
    fn errors_name_the_field() {
        let err = parse_row("0,1,2,x,4,5,6,7,8,9").unwrap_err();
        assert_eq!(err.field.as_deref(), Some("Gyroscope Z (deg/s) (field 4)"));
        let err = parse_row("-1,1,2,3,4,5,6,7,8,9").unwrap_err();
        assert_eq!(err.field.as_deref(), Some("Time (s) (field 1)"));
        let err = parse_row("0,1,2").unwrap_err();
        assert!(err.message.contains("expected 10"), "{err}");
        let err = parse_row("0,1,2,nan,4,5,6,7,8,9").unwrap_err();
        assert!(err.message.contains("finite"), "{err}");
    }

    #[test]
    fn a_written_row_reads_back() {
        let mut imu = ImuSample {
            header: header_at(1_250_000_000),
            specific_force_m_s2: [0.5, -1.25, 9.7],
            angular_rate_rad_s: [0.01, -0.2, 3.0],
            temperature_c: 25.0,
        };
        imu.header.seq = 3;
        let row = format_row(&imu, [18.0, -2.5, -45.0]);
        let (back, mag) = parse_row(&row).unwrap();
        assert_eq!(back.header.sample_ns, 1_250_000_000);
        for i in 0..3 {
            assert!((back.specific_force_m_s2[i] - imu.specific_force_m_s2[i]).abs() < 1e-12);
            assert!((back.angular_rate_rad_s[i] - imu.angular_rate_rad_s[i]).abs() < 1e-12);
        }
        assert_eq!(mag.field_ut, [18.0, -2.5, -45.0]);
    }

    #[test]
    fn the_header_is_required() {
        let mut format = XioFormat::default();
        let mut out = VecDeque::new();
        assert!(format.parse("0,1,2,3,4,5,6,7,8,9", &mut out).is_err());
        let mut format = XioFormat::default();
        format.parse(&COLUMNS.join(","), &mut out).unwrap();
        format.parse("0,1,2,3,4,5,6,7,8,9", &mut out).unwrap();
        assert_eq!(out.len(), 2);
    }
}

//! The offline output format: one CSV row per sample, with the truth at its instant.
//!
//! Columns, in order (SI units; cells of another sensor's columns are empty):
//!
//! | columns | meaning |
//! |---|---|
//! | `t_ns` | sample time, ns since the motion epoch (integer; also the header's `sample_ns`) |
//! | `channel` | a sensor kind's name: `imu`, `magnetometer`, `climate`, `ultrasonic`, `gnss` or `odometry` |
//! | `source` | the sensor's name (its random stream) |
//! | `seq` | the sensor's sample number, from 0 |
//! | `fx fy fz` | imu: specific force, body FLU, m/s² |
//! | `wx wy wz` | imu: angular rate, body, rad/s |
//! | `imu_temperature_c` | imu: die temperature, °C |
//! | `mx my mz` | magnetometer: field, body, µT |
//! | `temperature_c pressure_pa humidity_percent` | climate |
//! | `echo_count counter_period_s speed_of_sound_m_s distance_m range_valid` | ultrasonic; `range_valid` is 1 or 0, and `distance_m` is 0 when invalid |
//! | `latitude_rad longitude_rad height_m vel_n vel_e vel_d h_accuracy_m v_accuracy_m speed_accuracy_m_s fix_kind satellites` | gnss (WGS-84, NED m/s); `fix_kind` 0 is an outage, with every other gnss value 0 |
//! | `true_roll_rad true_pitch_rad true_yaw_rad` | truth: Z-Y-X Euler angles |
//! | `true_qw true_qx true_qy true_qz` | truth: attitude quaternion, body → ENU |
//! | `true_wx true_wy true_wz` | truth: body angular rate, rad/s |
//! | `true_fx true_fy true_fz` | truth: specific force, body, m/s² |
//! | `true_ax true_ay true_az` | truth: acceleration, ENU, m/s² |
//! | `true_ve true_vn true_vu` | truth: velocity, ENU, m/s |
//! | `true_pe true_pn true_pu` | truth: position, ENU from the start, m |
//! | `true_temperature_c true_pressure_pa true_humidity_percent` | truth: the air |
//! | `true_distance_m` | truth: one-way distance to the ultrasonic target, m |
//! | `left_ticks right_ticks left_speed_m_s right_speed_m_s forward_speed_m_s yaw_rate_rad_s` | odometry: encoder counts, wheel speeds, body forward speed (m/s) and yaw rate (rad/s) |
//!
//! Numbers are written in Rust's shortest round-trip form, so reading a file back gives the
//! exact values written, and the same records give the same bytes.
//!
//! The reader trusts the file no more than any other input: a line longer than
//! [`MAX_LINE_BYTES`] ends the reading (memory stays bounded whatever the file holds), and the
//! sample times must go forward, at most `shmfusion_formats::MAX_TIME_STEP_NS` per row (the
//! writer's rows are in time order): a row beyond is refused, and a second one in a row ends
//! the reading, as for every recorded format.

use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use shm_types::{
    Channel, ClimateSample, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample, SensorKind,
};

use crate::simulation::SimRecord;
use crate::truth::Truth;
use shm_types::SensorSample;

/// The header row.
pub const COLUMNS: [&str; 65] = [
    "t_ns",
    "channel",
    "source",
    "seq", //
    "fx",
    "fy",
    "fz",
    "wx",
    "wy",
    "wz",
    "imu_temperature_c", //
    "mx",
    "my",
    "mz", //
    "temperature_c",
    "pressure_pa",
    "humidity_percent", //
    "echo_count",
    "counter_period_s",
    "speed_of_sound_m_s",
    "distance_m",
    "range_valid", //
    "latitude_rad",
    "longitude_rad",
    "height_m",
    "vel_n",
    "vel_e",
    "vel_d",
    "h_accuracy_m",
    "v_accuracy_m",
    "speed_accuracy_m_s",
    "fix_kind",
    "satellites", //
    "true_roll_rad",
    "true_pitch_rad",
    "true_yaw_rad", //
    "true_qw",
    "true_qx",
    "true_qy",
    "true_qz", //
    "true_wx",
    "true_wy",
    "true_wz",
    "true_fx",
    "true_fy",
    "true_fz", //
    "true_ax",
    "true_ay",
    "true_az",
    "true_ve",
    "true_vn",
    "true_vu",
    "true_pe",
    "true_pn",
    "true_pu", //
    // truth of the surroundings: the air and the ultrasonic target's distance
    "true_temperature_c",
    "true_pressure_pa",
    "true_humidity_percent",
    "true_distance_m", //
    "left_ticks",
    "right_ticks",
    "left_speed_m_s",
    "right_speed_m_s",
    "forward_speed_m_s",
    "yaw_rate_rad_s",
];

/// Longest line the reader takes: a row of 65 shortest-round-trip numbers is under 1.5 KB.
pub const MAX_LINE_BYTES: usize = 4096;

/// First column of each group.
const IMU: usize = 4;
const MAG: usize = 11;
const CLIMATE: usize = 14;
const RANGE: usize = 17;
const GNSS: usize = 22;
const TRUTH: usize = 33;
const ENVIRONMENT: usize = 55;
const ODOMETRY: usize = 59;

/// What the `channel` column may hold.
const SENSOR_NAMES: &str = "expected imu, magnetometer, climate, ultrasonic, gnss or odometry";

/// A file that cannot be written or read as simulator output.
#[derive(Debug, thiserror::Error)]
pub enum SimCsvError {
    #[error("{origin}: {source}")]
    Io {
        origin: String,
        source: std::io::Error,
    },
    #[error("{origin}:{line}: {column} = {value:?}: {message}")]
    Field {
        origin: String,
        line: u64,
        column: String,
        value: String,
        message: String,
    },
    #[error("{origin}:{line}: {message}")]
    Row {
        origin: String,
        line: u64,
        message: String,
    },
}

/// Writes records as CSV rows.
pub struct SimCsvWriter<W: Write> {
    out: csv::Writer<W>,
}

impl<W: Write> SimCsvWriter<W> {
    /// Writes the header row.
    pub fn new(out: W) -> csv::Result<Self> {
        let mut out = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(out);
        out.write_record(COLUMNS)?;
        Ok(Self { out })
    }

    pub fn write(&mut self, record: &SimRecord) -> csv::Result<()> {
        let mut row = vec![String::new(); COLUMNS.len()];
        row[0] = record.t_ns.to_string();
        row[1] = record.measurement.channel().name().to_string();
        row[2] = record.source.clone();
        let put = |row: &mut Vec<String>, at: usize, values: &[f64]| {
            for (i, v) in values.iter().enumerate() {
                row[at + i] = v.to_string();
            }
        };
        let seq = match &record.measurement {
            SensorSample::Imu(s) => {
                put(&mut row, IMU, &s.specific_force_m_s2);
                put(&mut row, IMU + 3, &s.angular_rate_rad_s);
                put(&mut row, IMU + 6, &[s.temperature_c]);
                s.header.seq
            }
            SensorSample::Magnetometer(s) => {
                put(&mut row, MAG, &s.field_ut);
                s.header.seq
            }
            SensorSample::Climate(s) => {
                put(
                    &mut row,
                    CLIMATE,
                    &[s.temperature_c, s.pressure_pa, s.humidity_percent],
                );
                s.header.seq
            }
            SensorSample::Ultrasonic(s) => {
                row[RANGE] = s.echo_count.to_string();
                put(
                    &mut row,
                    RANGE + 1,
                    &[s.counter_period_s, s.speed_of_sound_m_s, s.distance_m],
                );
                row[RANGE + 4] = u8::from(s.valid).to_string();
                s.header.seq
            }
            SensorSample::Gnss(s) => {
                put(
                    &mut row,
                    GNSS,
                    &[s.latitude_rad, s.longitude_rad, s.height_m],
                );
                put(&mut row, GNSS + 3, &s.velocity_ned_m_s);
                put(
                    &mut row,
                    GNSS + 6,
                    &[
                        s.horizontal_accuracy_m,
                        s.vertical_accuracy_m,
                        s.speed_accuracy_m_s,
                    ],
                );
                row[GNSS + 9] = s.fix_kind.to_string();
                row[GNSS + 10] = s.satellites.to_string();
                s.header.seq
            }
            SensorSample::Odometry(s) => {
                row[ODOMETRY] = s.left_ticks.to_string();
                row[ODOMETRY + 1] = s.right_ticks.to_string();
                put(
                    &mut row,
                    ODOMETRY + 2,
                    &[
                        s.left_speed_m_s,
                        s.right_speed_m_s,
                        s.forward_speed_m_s,
                        s.yaw_rate_rad_s,
                    ],
                );
                s.header.seq
            }
        };
        row[3] = seq.to_string();
        let t = &record.truth;
        let q = t.attitude.quaternion();
        put(&mut row, TRUTH, t.euler_rad.as_slice());
        put(&mut row, TRUTH + 3, &[q.w, q.i, q.j, q.k]);
        for (k, v) in [
            &t.angular_rate_rad_s,
            &t.specific_force_m_s2,
            &t.acceleration_m_s2,
            &t.velocity_m_s,
            &t.position_m,
        ]
        .into_iter()
        .enumerate()
        {
            put(&mut row, TRUTH + 7 + 3 * k, v.as_slice());
        }
        let air = crate::environment::air(t.t_s);
        let distance = crate::environment::target_distance(t.t_s);
        put(
            &mut row,
            ENVIRONMENT,
            &[
                air.temperature_c,
                air.pressure_pa,
                air.humidity_percent,
                distance,
            ],
        );
        self.out.write_record(&row)
    }

    /// Flushes and returns the output.
    pub fn finish(self) -> Result<W, std::io::Error> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Reads every record of the simulator CSV at `path`.
pub fn read_sim_csv(path: &Path) -> Result<Vec<SimRecord>, SimCsvError> {
    let origin = path.display().to_string();
    let file = File::open(path).map_err(|source| SimCsvError::Io {
        origin: origin.clone(),
        source,
    })?;
    SimCsvReader::new(BufReader::new(file), &origin)?.collect()
}

/// Reads records one row at a time; a bad row is an error naming its line and column, and the
/// rows before it have already been returned.
pub struct SimCsvReader<R: Read> {
    rows: csv::StringRecordsIntoIter<BoundedLines<R>>,
    origin: String,
    /// Time of the last row returned, and whether the row after it was refused for its time.
    last_ns: Option<u64>,
    refused: bool,
    done: bool,
}

/// A reader that ends with an error at the first line longer than [`MAX_LINE_BYTES`], so that
/// the CSV parser never buffers more.
pub struct BoundedLines<R> {
    inner: R,
    line_bytes: usize,
    failed: bool,
}

impl<R: Read> Read for BoundedLines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.failed {
            return Ok(0);
        }
        // Never more than the rest of the allowed line, so the limit is checked before the
        // parser holds the bytes.
        let room = (MAX_LINE_BYTES + 1 - self.line_bytes).min(buf.len());
        let n = self.inner.read(&mut buf[..room])?;
        for &b in &buf[..n] {
            if b == b'\n' {
                self.line_bytes = 0;
            } else {
                self.line_bytes += 1;
                if self.line_bytes > MAX_LINE_BYTES {
                    self.failed = true;
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!("line longer than {MAX_LINE_BYTES} bytes: not a sim file row"),
                    ));
                }
            }
        }
        Ok(n)
    }
}

impl<R: Read> SimCsvReader<R> {
    /// Checks the header row.
    pub fn new(input: R, origin: &str) -> Result<Self, SimCsvError> {
        let input = BoundedLines {
            inner: input,
            line_bytes: 0,
            failed: false,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .from_reader(input);
        let headers = reader
            .headers()
            .map_err(|e| row_error(origin, 1, e.to_string()))?;
        if headers.iter().ne(COLUMNS.iter().copied()) {
            return Err(row_error(
                origin,
                1,
                format!(
                    "not a shmfusion sim file: the header must be `{}`",
                    COLUMNS.join(",")
                ),
            ));
        }
        Ok(Self {
            rows: reader.into_records(),
            origin: origin.to_string(),
            last_ns: None,
            refused: false,
            done: false,
        })
    }

    /// Refuses a row whose time goes back, or jumps ahead more than the limit.
    fn check_time(&mut self, record: SimRecord, line: u64) -> Result<SimRecord, SimCsvError> {
        let t = record.t_ns;
        let limit = shmfusion_formats::MAX_TIME_STEP_NS;
        let Some(last) = self.last_ns else {
            self.last_ns = Some(t);
            return Ok(record);
        };
        if t >= last && t - last <= limit {
            self.last_ns = Some(t);
            self.refused = false;
            return Ok(record);
        }
        let what = if t < last {
            format!("before the previous row's {last} ns: rows must be in time order")
        } else {
            format!(
                "{} s after the previous row's {last} ns; at most {} s between rows",
                (t - last) as f64 * 1e-9,
                limit / 1_000_000_000
            )
        };
        let message = if self.refused {
            self.done = true;
            format!("{what}, and so was the row before: the file jumps in time here, reading stops")
        } else {
            self.refused = true;
            format!("{what}: skipped")
        };
        Err(SimCsvError::Field {
            origin: self.origin.clone(),
            line,
            column: COLUMNS[0].to_string(),
            value: t.to_string(),
            message,
        })
    }
}

fn row_error(origin: &str, line: u64, message: String) -> SimCsvError {
    SimCsvError::Row {
        origin: origin.to_string(),
        line,
        message,
    }
}

impl<R: Read> Iterator for SimCsvReader<R> {
    type Item = Result<SimRecord, SimCsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let row = match self.rows.next()? {
            Ok(row) => row,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                // A read error (the line limit included) cannot be read past.
                if matches!(e.kind(), csv::ErrorKind::Io(_)) {
                    self.done = true;
                }
                return Some(Err(row_error(&self.origin, line, e.to_string())));
            }
        };
        let line = row.position().map_or(0, |p| p.line());
        let record = Row {
            row: &row,
            origin: &self.origin,
        }
        .record();
        Some(record.and_then(|r| self.check_time(r, line)))
    }
}

/// One data row being decoded.
struct Row<'a> {
    row: &'a csv::StringRecord,
    origin: &'a str,
}

impl Row<'_> {
    fn line(&self) -> u64 {
        self.row.position().map_or(0, |p| p.line())
    }

    fn cell(&self, column: usize) -> &str {
        self.row.get(column).unwrap_or("")
    }

    fn error(&self, column: usize, message: &str) -> SimCsvError {
        SimCsvError::Field {
            origin: self.origin.to_string(),
            line: self.line(),
            column: COLUMNS[column].to_string(),
            value: self.cell(column).to_string(),
            message: message.to_string(),
        }
    }

    fn parse<T: std::str::FromStr>(&self, column: usize, what: &str) -> Result<T, SimCsvError> {
        self.cell(column)
            .parse()
            .map_err(|_| self.error(column, &format!("expected {what}")))
    }

    fn number(&self, column: usize) -> Result<f64, SimCsvError> {
        let x: f64 = self.parse(column, "a number")?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.error(column, "expected a finite number"))
        }
    }

    fn numbers<const N: usize>(&self, at: usize) -> Result<[f64; N], SimCsvError> {
        let mut out = [0.0; N];
        for (i, x) in out.iter_mut().enumerate() {
            *x = self.number(at + i)?;
        }
        Ok(out)
    }

    fn vector(&self, at: usize) -> Result<Vector3<f64>, SimCsvError> {
        Ok(Vector3::from(self.numbers::<3>(at)?))
    }

    fn record(&self) -> Result<SimRecord, SimCsvError> {
        if self.row.len() != COLUMNS.len() {
            return Err(row_error(
                self.origin,
                self.line(),
                format!("{} columns, expected {}", self.row.len(), COLUMNS.len()),
            ));
        }
        let t_ns: u64 = self.parse(0, "a whole number of nanoseconds")?;
        let seq: u64 = self.parse(3, "a whole sample number")?;
        let channel = Channel::ALL
            .into_iter()
            .find(|c| c.name() == self.cell(1))
            .ok_or_else(|| self.error(1, SENSOR_NAMES))?;
        let mut measurement = match channel {
            Channel::Sensor(SensorKind::Imu) => {
                let [temperature_c] = self.numbers(IMU + 6)?;
                SensorSample::Imu(ImuSample {
                    specific_force_m_s2: self.numbers(IMU)?,
                    angular_rate_rad_s: self.numbers(IMU + 3)?,
                    temperature_c,
                    ..Default::default()
                })
            }
            Channel::Sensor(SensorKind::Magnetometer) => SensorSample::Magnetometer(MagSample {
                field_ut: self.numbers(MAG)?,
                ..Default::default()
            }),
            Channel::Sensor(SensorKind::Climate) => {
                let [temperature_c, pressure_pa, humidity_percent] = self.numbers(CLIMATE)?;
                SensorSample::Climate(ClimateSample {
                    temperature_c,
                    pressure_pa,
                    humidity_percent,
                    ..Default::default()
                })
            }
            Channel::Sensor(SensorKind::Ultrasonic) => {
                let [counter_period_s, speed_of_sound_m_s, distance_m] = self.numbers(RANGE + 1)?;
                let valid = match self.cell(RANGE + 4) {
                    "1" => true,
                    "0" => false,
                    _ => return Err(self.error(RANGE + 4, "expected 1 or 0")),
                };
                SensorSample::Ultrasonic(RangeSample {
                    echo_count: self.parse(RANGE, "a whole echo count")?,
                    counter_period_s,
                    speed_of_sound_m_s,
                    distance_m,
                    valid,
                    ..Default::default()
                })
            }
            Channel::Sensor(SensorKind::Gnss) => {
                let [latitude_rad, longitude_rad, height_m] = self.numbers(GNSS)?;
                let [horizontal_accuracy_m, vertical_accuracy_m, speed_accuracy_m_s] =
                    self.numbers(GNSS + 6)?;
                SensorSample::Gnss(GnssFix {
                    latitude_rad,
                    longitude_rad,
                    height_m,
                    velocity_ned_m_s: self.numbers(GNSS + 3)?,
                    horizontal_accuracy_m,
                    vertical_accuracy_m,
                    speed_accuracy_m_s,
                    fix_kind: self.parse(GNSS + 9, "a fix kind number")?,
                    satellites: self.parse(GNSS + 10, "a satellite count")?,
                    ..Default::default()
                })
            }
            Channel::Sensor(SensorKind::Odometry) => {
                let [left_speed_m_s, right_speed_m_s, forward_speed_m_s, yaw_rate_rad_s] =
                    self.numbers(ODOMETRY + 2)?;
                SensorSample::Odometry(OdometrySample {
                    left_ticks: self.parse(ODOMETRY, "a whole encoder count")?,
                    right_ticks: self.parse(ODOMETRY + 1, "a whole encoder count")?,
                    left_speed_m_s,
                    right_speed_m_s,
                    forward_speed_m_s,
                    yaw_rate_rad_s,
                    ..Default::default()
                })
            }
            _ => return Err(self.error(1, SENSOR_NAMES)),
        };
        let header = measurement.header_mut();
        header.seq = seq;
        header.sample_ns = t_ns;
        header.publish_ns = t_ns;
        let [w, x, y, z] = self.numbers(TRUTH + 3)?;
        let quaternion = Quaternion::new(w, x, y, z);
        if (quaternion.norm() - 1.0).abs() > 1e-6 {
            return Err(self.error(TRUTH + 3, "the truth quaternion is not a unit quaternion"));
        }
        let truth = Truth {
            t_s: t_ns as f64 * 1e-9,
            // Already unit to rounding: keep the written components exactly.
            attitude: UnitQuaternion::new_unchecked(quaternion),
            euler_rad: self.vector(TRUTH)?,
            angular_rate_rad_s: self.vector(TRUTH + 7)?,
            specific_force_m_s2: self.vector(TRUTH + 10)?,
            acceleration_m_s2: self.vector(TRUTH + 13)?,
            velocity_m_s: self.vector(TRUTH + 16)?,
            position_m: self.vector(TRUTH + 19)?,
        };
        // The environment columns are checked but not kept: they follow from t_ns.
        self.numbers::<4>(ENVIRONMENT)?;
        Ok(SimRecord {
            t_ns,
            source: self.cell(2).to_string(),
            measurement,
            truth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Preset, RigSensor, Scenario, Simulation};

    pub(crate) fn rig() -> Vec<RigSensor> {
        [
            (Preset::Mpu6050, 200.0),
            (Preset::Hmc5883l, 50.0),
            (Preset::Bme280, 10.0),
            (Preset::Ma40b8, 10.0),
            (Preset::GnssL1, 5.0),
            (Preset::Encoders, 50.0),
        ]
        .into_iter()
        .map(|(p, rate_hz)| RigSensor {
            name: p.channel().name().to_string(),
            rate_hz,
            settings: p.settings(),
        })
        .collect()
    }

    fn csv_of(seed: u64) -> (Vec<SimRecord>, Vec<u8>) {
        let records: Vec<_> =
            Simulation::new(Scenario::Manoeuvre.trajectory(seed), rig(), seed, true, 3.0).collect();
        let mut writer = SimCsvWriter::new(Vec::new()).unwrap();
        for r in &records {
            writer.write(r).unwrap();
        }
        (records, writer.finish().unwrap())
    }

    #[test]
    fn reading_gives_back_exactly_what_was_written() {
        let (records, bytes) = csv_of(5);
        // 3 s of the IMU, magnetometer, climate, ultrasonic, GNSS and wheel encoders.
        assert_eq!(records.len(), 600 + 150 + 30 + 30 + 15 + 150);
        let read: Vec<_> = SimCsvReader::new(bytes.as_slice(), "mem")
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(read.len(), records.len());
        for (a, b) in records.iter().zip(&read) {
            assert_eq!(a.measurement, b.measurement);
            assert_eq!(a.t_ns, b.t_ns);
            assert_eq!(a.truth.position_m, b.truth.position_m);
            assert_eq!(a.truth.attitude.quaternion(), b.truth.attitude.quaternion());
        }
    }

    #[test]
    fn bad_cells_are_named_by_line_and_column() {
        let (_, bytes) = csv_of(5);
        let text = String::from_utf8(bytes).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        // Line 8: the second IMU row (the first six rows are every sensor at t = 0).
        lines[7] = lines[7].replacen(",imu,", ",imx,", 1);
        let bad = lines.join("\n");
        let results: Vec<_> = SimCsvReader::new(bad.as_bytes(), "f.csv")
            .unwrap()
            .collect();
        assert!(results[..6].iter().all(Result::is_ok));
        let message = results[6].as_ref().unwrap_err().to_string();
        assert!(
            message.starts_with("f.csv:8: channel = \"imx\""),
            "{message}"
        );
        assert!(results[7].is_ok(), "a bad row does not stop the reader");
        let not_sim = SimCsvReader::new("a,b\n1,2\n".as_bytes(), "g.csv")
            .err()
            .unwrap()
            .to_string();
        assert!(
            not_sim.starts_with("g.csv:1: not a shmfusion sim file"),
            "{not_sim}"
        );
    }

    #[test]
    fn times_and_line_lengths_are_not_trusted() {
        let (records, bytes) = csv_of(5);
        let text = String::from_utf8(bytes).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        // Line 10's time jumped to 1e5 s: that row alone is refused.
        let (_, rest) = lines[9].split_once(',').unwrap();
        lines[9] = format!("100000000000000,{rest}");
        let read = |lines: &[String]| -> Vec<Result<SimRecord, SimCsvError>> {
            SimCsvReader::new(lines.join("\n").as_bytes(), "f.csv")
                .unwrap()
                .collect()
        };
        let results = read(&lines);
        assert_eq!(results.len(), records.len());
        let errors: Vec<String> = results
            .iter()
            .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
            .collect();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].starts_with("f.csv:10: t_ns = \"100000000000000\""),
            "{}",
            errors[0]
        );
        // Two in a row: the file jumps, and the reading stops there.
        let (_, rest) = lines[10].split_once(',').unwrap();
        lines[10] = format!("100000000000001,{rest}");
        let results = read(&lines);
        assert_eq!(results.len(), 10);
        assert!(results[9]
            .as_ref()
            .unwrap_err()
            .to_string()
            .contains("reading stops"));
        // A line without end: one error, nothing buffered beyond the limit.
        let mut lines: Vec<String> = text.lines().take(3).map(str::to_string).collect();
        lines.push("9".repeat(10 * MAX_LINE_BYTES));
        lines.push(text.lines().nth(3).unwrap().to_string());
        let results = read(&lines);
        assert_eq!(results.len(), 3, "{:?}", results.last());
        assert!(results[2]
            .as_ref()
            .unwrap_err()
            .to_string()
            .contains("longer than"));
    }
}

//! NMEA 0183 from a GNSS receiver: GGA (position, fix quality, satellites, HDOP, height),
//! RMC (position, speed and course over ground, validity) and VTG (speed and course), each
//! with its `*hh` checksum, which is required.
//!
//! [`parse_sentence`] reads one sentence; a [`FixAssembler`] turns the stream of sentences into
//! [`GnssFix`]es: one per GGA, with the velocity from the RMC or VTG of the same epoch (receivers
//! send RMC and VTG before GGA, u-blox for one), or one per valid RMC when the receiver sends no
//! GGA at all. Other sentence types (GSA, GSV, GLL, ...) are recognised as such and ignored.
//!
//! # What NMEA does not carry
//! * Vertical velocity: `velocity_ned_m_s[2]` is NaN.
//! * Accuracies: GGA gives only HDOP. The one-sigma horizontal accuracy is HDOP times the user
//!   equivalent range error, 6.3 m by default (the dissertation's pseudorange budget, §2.3
//!   Table 2.1), and the speed accuracy HDOP times its pseudo-velocity budget, 0.09 m/s. No VDOP,
//!   so `vertical_accuracy_m` is NaN.
//! * Ellipsoidal height: GGA gives the altitude above mean sea level and the geoid separation;
//!   their sum is the WGS-84 height. Without a separation the height is NaN, not the MSL altitude.
//!
//! # Time
//! A fix read from a file carries the receiver's UTC time of day as `sample_ns` (ns since
//! midnight); the serial driver replaces it by the `CLOCK_MONOTONIC` time of line receipt.

use std::collections::VecDeque;

use shm_types::{FixKind, GnssFix};

use crate::error::{quote, LineError, Problem};
use crate::record::{header_at, SensorSample};
use crate::text_file::LineFormat;

/// Longest sentence NMEA 0183 allows, `$` to `\n` included.
pub const MAX_SENTENCE_BYTES: usize = 82;

const KNOT_M_S: f64 = 1852.0 / 3600.0;

/// Error figures for fixes, which NMEA does not carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmeaSettings {
    /// User equivalent range error, m: horizontal accuracy = HDOP × this.
    pub uere_m: f64,
    /// Pseudo-velocity error, m/s: speed accuracy = HDOP × this.
    pub velocity_error_m_s: f64,
}

impl Default for NmeaSettings {
    fn default() -> Self {
        NmeaSettings {
            uere_m: 6.3,
            velocity_error_m_s: 0.09,
        }
    }
}

/// GGA: the fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gga {
    /// UTC time of day, ns.
    pub time_ns: u64,
    /// `None` without a fix (empty fields).
    pub position: Option<(f64, f64)>,
    /// The quality digit: 0 none, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float, 6 dead reckoning.
    pub quality: u8,
    pub satellites: u32,
    pub hdop: Option<f64>,
    /// Altitude above mean sea level, m.
    pub altitude_msl_m: Option<f64>,
    /// Geoid height above the ellipsoid, m.
    pub geoid_separation_m: Option<f64>,
}

/// RMC: recommended minimum data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rmc {
    pub time_ns: u64,
    /// Status `A`; `V` means the receiver itself calls the data invalid.
    pub valid: bool,
    pub position: Option<(f64, f64)>,
    pub velocity: Option<GroundVelocity>,
}

/// Speed and course over ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundVelocity {
    pub speed_m_s: f64,
    /// True course, rad from north, clockwise. `None` when the receiver leaves it empty (at
    /// standstill many do).
    pub course_rad: Option<f64>,
}

impl GroundVelocity {
    /// North and east components; with no course only a zero speed has a direction.
    fn north_east(&self) -> Option<(f64, f64)> {
        match self.course_rad {
            Some(c) => Some((self.speed_m_s * c.cos(), self.speed_m_s * c.sin())),
            None if self.speed_m_s == 0.0 => Some((0.0, 0.0)),
            None => None,
        }
    }
}

/// One sentence.
#[derive(Debug, Clone, PartialEq)]
pub enum Sentence {
    Gga(Gga),
    Rmc(Rmc),
    /// VTG's speed and course; `None` when its fields are empty (no fix).
    Vtg(Option<GroundVelocity>),
    /// A valid sentence of another type, e.g. `GSV`.
    Other(String),
}

/// Parses one sentence, `$` to checksum, without the line ending.
pub fn parse_sentence(line: &str) -> Result<Sentence, LineError> {
    let line = line.trim_end();
    if line.len() > MAX_SENTENCE_BYTES {
        return Err(LineError::line(
            Problem::Overlong,
            format!(
                "sentence too long ({} bytes, NMEA allows {MAX_SENTENCE_BYTES})",
                line.len()
            ),
        ));
    }
    let Some(body) = line.strip_prefix('$') else {
        return Err(LineError::line(
            Problem::Format,
            format!("not an NMEA sentence (no leading `$`): {}", quote(line, 24)),
        ));
    };
    let Some((body, checksum)) = body.rsplit_once('*') else {
        return Err(LineError::line(Problem::Checksum, "no checksum (`*hh`)"));
    };
    let expected = u8::from_str_radix(checksum, 16)
        .ok()
        .filter(|_| checksum.len() == 2)
        .ok_or_else(|| {
            LineError::field(
                "checksum",
                format!("not two hex digits: {}", quote(checksum, 8)),
            )
        })?;
    let actual = body.bytes().fold(0u8, |x, b| x ^ b);
    if actual != expected {
        return Err(LineError {
            problem: Problem::Checksum,
            ..LineError::field(
                "checksum",
                format!("is {expected:02X}, the sentence gives {actual:02X}"),
            )
        });
    }
    let fields: Vec<&str> = body.split(',').collect();
    let address = fields[0];
    if address.len() != 5 || !address.bytes().all(|b| b.is_ascii_alphanumeric()) {
        return Err(LineError::field(
            "address",
            format!("not a talker and type: {}", quote(address, 8)),
        ));
    }
    let kind = &address[2..];
    let sentence = SentenceFields::new(kind, &fields);
    match kind {
        "GGA" => sentence.gga().map(Sentence::Gga),
        "RMC" => sentence.rmc().map(Sentence::Rmc),
        "VTG" => sentence.vtg().map(Sentence::Vtg),
        _ => Ok(Sentence::Other(kind.to_string())),
    }
}

/// The fields of one sentence, with names for errors.
struct SentenceFields<'a> {
    kind: &'a str,
    fields: &'a [&'a str],
}

impl<'a> SentenceFields<'a> {
    fn new(kind: &'a str, fields: &'a [&'a str]) -> Self {
        SentenceFields { kind, fields }
    }

    fn need(&self, count: usize) -> Result<(), LineError> {
        if self.fields.len() < count {
            return Err(LineError::line(
                Problem::FieldCount,
                format!(
                    "{} needs at least {} fields, found {}",
                    self.kind,
                    count - 1,
                    self.fields.len() - 1
                ),
            ));
        }
        Ok(())
    }

    fn error(&self, name: &str, message: impl Into<String>) -> LineError {
        LineError::field(format!("{} {name}", self.kind), message)
    }

    fn text(&self, index: usize) -> &'a str {
        self.fields.get(index).copied().unwrap_or("")
    }

    fn number(&self, index: usize, name: &str) -> Result<Option<f64>, LineError> {
        let text = self.text(index);
        if text.is_empty() {
            return Ok(None);
        }
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(self.error(name, format!("not a number: {}", quote(text, 16)))),
        }
    }

    /// `hhmmss.sss` → ns since midnight.
    fn time(&self, index: usize) -> Result<u64, LineError> {
        let text = self.text(index);
        let bad = || self.error("time", format!("not hhmmss.ss: {}", quote(text, 16)));
        // Digits only where the fields are cut: a multi-byte character there would not fall on
        // a character boundary.
        if text.len() < 6 || !text.as_bytes()[..6].iter().all(u8::is_ascii_digit) {
            return Err(bad());
        }
        let part = |r: std::ops::Range<usize>| text[r].parse::<u64>().map_err(|_| bad());
        let (h, m) = (part(0..2)?, part(2..4)?);
        let seconds: f64 = text[4..].parse().map_err(|_| bad())?;
        if h > 23 || m > 59 || !(0.0..61.0).contains(&seconds) {
            return Err(bad());
        }
        Ok((h * 3600 + m * 60) * 1_000_000_000 + (seconds * 1e9).round() as u64)
    }

    /// `ddmm.mmmm,N` / `dddmm.mmmm,E` → rad; both empty means no position.
    fn coordinate(
        &self,
        index: usize,
        name: &str,
        max_deg: f64,
        positive: char,
        negative: char,
    ) -> Result<Option<f64>, LineError> {
        let (text, side) = (self.text(index), self.text(index + 1));
        if text.is_empty() && side.is_empty() {
            return Ok(None);
        }
        let value: f64 = text
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite() && *x >= 0.0)
            .ok_or_else(|| {
                self.error(
                    name,
                    format!("not degrees and minutes: {}", quote(text, 16)),
                )
            })?;
        let degrees = (value / 100.0).trunc();
        let minutes = value - degrees * 100.0;
        let angle = degrees + minutes / 60.0;
        if minutes >= 60.0 || angle > max_deg {
            return Err(self.error(name, format!("out of range: {text}")));
        }
        let sign = match side.chars().next() {
            Some(c) if c == positive && side.len() == 1 => 1.0,
            Some(c) if c == negative && side.len() == 1 => -1.0,
            _ => {
                return Err(self.error(
                    name,
                    format!(
                        "hemisphere must be {positive} or {negative}, found {}",
                        quote(side, 4)
                    ),
                ))
            }
        };
        Ok(Some(sign * angle.to_radians()))
    }

    fn position(&self, index: usize) -> Result<Option<(f64, f64)>, LineError> {
        let latitude = self.coordinate(index, "latitude", 90.0, 'N', 'S')?;
        let longitude = self.coordinate(index + 2, "longitude", 180.0, 'E', 'W')?;
        match (latitude, longitude) {
            (Some(lat), Some(lon)) => Ok(Some((lat, lon))),
            (None, None) => Ok(None),
            _ => Err(self.error(
                "position",
                "latitude and longitude must both be given or both empty",
            )),
        }
    }

    fn velocity(
        &self,
        speed_knots: usize,
        course: usize,
    ) -> Result<Option<GroundVelocity>, LineError> {
        let Some(knots) = self.number(speed_knots, "speed")? else {
            return Ok(None);
        };
        if knots < 0.0 {
            return Err(self.error("speed", format!("negative: {knots}")));
        }
        Ok(Some(GroundVelocity {
            speed_m_s: knots * KNOT_M_S,
            course_rad: self.number(course, "course")?.map(f64::to_radians),
        }))
    }

    fn gga(&self) -> Result<Gga, LineError> {
        // $xxGGA,time,lat,N,lon,E,quality,satellites,hdop,altitude,M,separation,M,age,station
        self.need(12)?;
        let quality = self.text(6);
        let quality = quality
            .parse::<u8>()
            .ok()
            .filter(|q| *q <= 9)
            .ok_or_else(|| {
                self.error("quality", format!("not a digit 0-9: {}", quote(quality, 4)))
            })?;
        let satellites = match self.text(7) {
            "" => 0,
            text => text.parse::<u32>().map_err(|_| {
                self.error("satellites", format!("not a count: {}", quote(text, 8)))
            })?,
        };
        Ok(Gga {
            time_ns: self.time(1)?,
            position: self.position(2)?,
            quality,
            satellites,
            hdop: self.number(8, "HDOP")?,
            altitude_msl_m: self.number(9, "altitude")?,
            geoid_separation_m: self.number(11, "geoid separation")?,
        })
    }

    fn rmc(&self) -> Result<Rmc, LineError> {
        // $xxRMC,time,status,lat,N,lon,E,speed,course,date,variation,E[,mode[,nav status]]
        self.need(10)?;
        let valid = match self.text(2) {
            "A" => true,
            "V" => false,
            other => {
                return Err(self.error(
                    "status",
                    format!("must be A or V, found {}", quote(other, 4)),
                ))
            }
        };
        Ok(Rmc {
            time_ns: self.time(1)?,
            valid,
            position: self.position(3)?,
            velocity: self.velocity(7, 8)?,
        })
    }

    fn vtg(&self) -> Result<Option<GroundVelocity>, LineError> {
        // $xxVTG,course,T,course magnetic,M,speed,N,speed,K[,mode]
        self.need(8)?;
        self.velocity(5, 1)
    }
}

/// Turns sentences into fixes (see the module documentation).
#[derive(Debug, Default)]
pub struct FixAssembler {
    settings: NmeaSettings,
    /// North and east velocity of the current epoch, from RMC or VTG.
    velocity: Option<(f64, f64)>,
    gga_seen: bool,
    /// An RMC came while no GGA had been seen yet.
    rmc_pending: bool,
    /// The receiver sends RMC but no GGA: every valid RMC is a fix.
    rmc_only: bool,
}

impl FixAssembler {
    pub fn new(settings: NmeaSettings) -> Self {
        FixAssembler {
            settings,
            ..Default::default()
        }
    }

    /// The fix completed by `sentence`, if any.
    pub fn push(&mut self, sentence: &Sentence) -> Option<GnssFix> {
        match sentence {
            Sentence::Gga(gga) => {
                self.gga_seen = true;
                let velocity = self.velocity.take();
                Some(self.gga_fix(gga, velocity))
            }
            Sentence::Rmc(rmc) => {
                let velocity = rmc.velocity.as_ref().and_then(GroundVelocity::north_east);
                if self.rmc_only {
                    return Some(self.rmc_fix(rmc, velocity));
                }
                // A second RMC with no GGA since the first: the receiver sends no GGA.
                if self.rmc_pending && !self.gga_seen {
                    self.rmc_only = true;
                    return Some(self.rmc_fix(rmc, velocity));
                }
                self.rmc_pending = true;
                self.velocity = velocity.filter(|_| rmc.valid);
                None
            }
            Sentence::Vtg(velocity) => {
                if let Some(v) = velocity.as_ref().and_then(GroundVelocity::north_east) {
                    self.velocity = Some(v);
                }
                None
            }
            Sentence::Other(_) => None,
        }
    }

    fn fix(
        &self,
        time_ns: u64,
        position: Option<(f64, f64)>,
        velocity: Option<(f64, f64)>,
    ) -> GnssFix {
        let (latitude_rad, longitude_rad) = position.unwrap_or((f64::NAN, f64::NAN));
        let (north, east) = velocity.unwrap_or((f64::NAN, f64::NAN));
        GnssFix {
            header: header_at(time_ns),
            latitude_rad,
            longitude_rad,
            height_m: f64::NAN,
            velocity_ned_m_s: [north, east, f64::NAN],
            horizontal_accuracy_m: f64::NAN,
            vertical_accuracy_m: f64::NAN,
            speed_accuracy_m_s: f64::NAN,
            fix_kind: FixKind::None as u32,
            satellites: 0,
        }
    }

    fn gga_fix(&self, gga: &Gga, velocity: Option<(f64, f64)>) -> GnssFix {
        let mut fix = self.fix(gga.time_ns, gga.position, velocity);
        let kind = match (gga.position, gga.quality) {
            (None, _) => FixKind::None,
            (_, 1 | 3) => FixKind::Fix3d,
            (_, 2) => FixKind::Differential,
            (_, 4) => FixKind::RtkFixed,
            (_, 5) => FixKind::RtkFloat,
            // 0 no fix, 6 dead reckoning, 7 manual input, 8 simulator: not a measurement.
            _ => FixKind::None,
        };
        fix.fix_kind = kind as u32;
        fix.satellites = gga.satellites;
        if let (Some(altitude), Some(separation)) = (gga.altitude_msl_m, gga.geoid_separation_m) {
            fix.height_m = altitude + separation;
        }
        if let Some(hdop) = gga.hdop {
            fix.horizontal_accuracy_m = hdop * self.settings.uere_m;
            fix.speed_accuracy_m_s = hdop * self.settings.velocity_error_m_s;
        }
        fix
    }

    fn rmc_fix(&self, rmc: &Rmc, velocity: Option<(f64, f64)>) -> GnssFix {
        let position = rmc.position.filter(|_| rmc.valid);
        let mut fix = self.fix(rmc.time_ns, position, velocity.filter(|_| rmc.valid));
        if position.is_some() {
            fix.fix_kind = FixKind::Fix2d as u32;
        }
        fix
    }
}

const DAY_NS: u64 = 86_400_000_000_000;

/// Reads NMEA sentences from a file: one record per fix.
///
/// A fix's time is UTC time of day, which starts again at midnight: a fix more than half a day
/// before the previous one is taken as the next day's, so a recording across midnight keeps
/// going forward (`sample_ns` then counts from the first day's midnight).
#[derive(Debug, Default)]
pub struct NmeaFormat {
    assembler: FixAssembler,
    day_offset_ns: u64,
    last_ns: Option<u64>,
}

impl NmeaFormat {
    pub fn new(settings: NmeaSettings) -> Self {
        NmeaFormat {
            assembler: FixAssembler::new(settings),
            ..Default::default()
        }
    }
}

impl LineFormat for NmeaFormat {
    fn parse(&mut self, line: &str, out: &mut VecDeque<SensorSample>) -> Result<(), LineError> {
        let sentence = parse_sentence(line)?;
        if let Some(mut fix) = self.assembler.push(&sentence) {
            let mut t = fix.header.sample_ns.saturating_add(self.day_offset_ns);
            if self.last_ns.is_some_and(|last| t + DAY_NS / 2 < last) {
                self.day_offset_ns = self.day_offset_ns.saturating_add(DAY_NS);
                t = t.saturating_add(DAY_NS);
            }
            self.last_ns = Some(t);
            fix.header.sample_ns = t;
            out.push_back(SensorSample::Gnss(fix));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Real receiver output: the NMEA reference examples (Dublin, from a SiRF-based module, and
    // the classic Munich example).
    const GGA: &str = "$GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*76";
    const RMC: &str = "$GPRMC,092750.000,A,5321.6802,N,00630.3372,W,0.02,31.66,280511,,,A*43";
    const GGA_MUNICH: &str = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
    const RMC_MUNICH: &str = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A";
    const VTG: &str = "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48";

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn gga_fields() {
        let Sentence::Gga(gga) = parse_sentence(GGA).unwrap() else {
            panic!()
        };
        assert_eq!(gga.time_ns, (9 * 3600 + 27 * 60 + 50) * 1_000_000_000);
        let (lat, lon) = gga.position.unwrap();
        assert!(close(lat.to_degrees(), 53.0 + 21.6802 / 60.0, 1e-12));
        assert!(close(lon.to_degrees(), -(6.0 + 30.3372 / 60.0), 1e-12));
        assert_eq!((gga.quality, gga.satellites), (1, 8));
        assert_eq!(gga.hdop, Some(1.03));
        let fix = FixAssembler::default().push(&Sentence::Gga(gga)).unwrap();
        assert!(close(fix.height_m, 61.7 + 55.2, 1e-9));
        assert_eq!(fix.fix_kind, FixKind::Fix3d as u32);
        assert!(close(fix.horizontal_accuracy_m, 1.03 * 6.3, 1e-12));
        assert!(fix.vertical_accuracy_m.is_nan());
    }

    #[test]
    fn rmc_and_vtg_give_the_velocity_of_the_next_gga() {
        let mut assembler = FixAssembler::default();
        // u-blox order: RMC, VTG, GGA. The first GGA starts GGA mode.
        for line in [GGA_MUNICH, RMC_MUNICH] {
            assembler.push(&parse_sentence(line).unwrap());
        }
        let fix = assembler
            .push(&parse_sentence(GGA_MUNICH).unwrap())
            .unwrap();
        let speed = 22.4 * 1852.0 / 3600.0;
        let course = 84.4f64.to_radians();
        assert!(close(fix.velocity_ned_m_s[0], speed * course.cos(), 1e-9));
        assert!(close(fix.velocity_ned_m_s[1], speed * course.sin(), 1e-9));
        assert!(fix.velocity_ned_m_s[2].is_nan());
        assert!(assembler.push(&parse_sentence(VTG).unwrap()).is_none());
        let fix = assembler
            .push(&parse_sentence(GGA_MUNICH).unwrap())
            .unwrap();
        let speed = 5.5 * 1852.0 / 3600.0;
        assert!(close(
            fix.velocity_ned_m_s[0],
            speed * 54.7f64.to_radians().cos(),
            1e-9
        ));
        // Used once: the next epoch without RMC/VTG has no velocity.
        let fix = assembler
            .push(&parse_sentence(GGA_MUNICH).unwrap())
            .unwrap();
        assert!(fix.velocity_ned_m_s[0].is_nan());
    }

    #[test]
    fn rmc_alone_gives_2d_fixes() {
        let mut assembler = FixAssembler::default();
        let rmc = parse_sentence(RMC).unwrap();
        assert!(assembler.push(&rmc).is_none());
        let fix = assembler.push(&rmc).unwrap();
        assert_eq!(fix.fix_kind, FixKind::Fix2d as u32);
        assert!(close(
            fix.latitude_rad.to_degrees(),
            53.0 + 21.6802 / 60.0,
            1e-12
        ));
        assert!(fix.height_m.is_nan());
    }

    #[test]
    fn no_fix_sentences_parse_to_no_fix() {
        let line = "$GPGGA,002153.000,,,,,0,00,,,M,,M,,*70";
        let fix = FixAssembler::default()
            .push(&parse_sentence(&with_checksum(line)).unwrap())
            .unwrap();
        assert_eq!(fix.fix_kind, FixKind::None as u32);
        assert!(fix.latitude_rad.is_nan());
    }

    /// `line` with its checksum recomputed (for hand-made variants of real sentences).
    fn with_checksum(line: &str) -> String {
        let body = &line[1..line.rfind('*').unwrap()];
        let sum = body.bytes().fold(0u8, |x, b| x ^ b);
        format!("${body}*{sum:02X}")
    }

    #[test]
    fn bad_sentences_are_errors() {
        let bad_sum = GGA.replace("*76", "*77");
        let e = parse_sentence(&bad_sum).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("checksum"), "{e}");
        assert_eq!(e.problem, Problem::Checksum);
        assert!(parse_sentence(GGA.split('*').next().unwrap()).is_err());
        assert!(parse_sentence("GPGGA,1*00").is_err());
        let e = parse_sentence(&with_checksum(
            "$GPGGA,092750.000,53x1.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*00",
        ))
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("GGA latitude"), "{e}");
        let e = parse_sentence(&with_checksum(
            "$GPGGA,092750.000,5321.6802,Q,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*00",
        ))
        .unwrap_err();
        assert!(e.message.contains("hemisphere"), "{e}");
        let e = parse_sentence(&with_checksum("$GPRMC,092750.000,A,5321.6802*00")).unwrap_err();
        assert!(e.message.contains("needs at least"), "{e}");
        let e = parse_sentence(&with_checksum("$GPGGA,256099,,,,,0,00,,,M,,M,,*00")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("GGA time"), "{e}");
        let long = format!("$GPGSV,{}*00", "1".repeat(90));
        assert!(parse_sentence(&long)
            .unwrap_err()
            .message
            .contains("too long"));
        assert_eq!(
            parse_sentence("$GPGSA,A,3,04,05,,09,12,,,24,,,,,2.5,1.3,2.1*39").unwrap(),
            Sentence::Other("GSA".into())
        );
    }
}

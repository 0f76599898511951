//! Serial: a device on a tty sending text lines, the dissertation's device line, NMEA 0183 or a
//! wheel-encoder board's lines.
//!
//! Each line is stamped with `CLOCK_MONOTONIC` at the read that delivered its end (the
//! acquisition time as this computer sees it), converted to SI units and published; the device's
//! own time field is not used, and no calibration is applied. Bad lines (wrong field count,
//! non-numeric fields, NMEA checksum, overlong, binary garbage) are counted by kind, logged at a
//! limited rate and skipped. A device that goes away (end of file, EIO when a USB adapter is
//! unplugged or a pty's other end closes) is reported and reopened with exponential backoff;
//! the partial line it left is dropped.

mod tty;

use std::os::fd::{AsFd, OwnedFd};
use std::time::Duration;

use nix::errno::Errno;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use shmfusion_config::{SensorKind, SerialFormat, SerialSettings};
use shmfusion_formats::device::parse_line;
use shmfusion_formats::lines::{Line, LineSplitter};
use shmfusion_formats::nmea::{parse_sentence, FixAssembler, MAX_SENTENCE_BYTES};
use shmfusion_formats::odometry::{parse_encoder_line, EncoderLines, MAX_ENCODER_LINE_BYTES};
use shmfusion_formats::{LineError, NmeaSettings, Problem, SensorSample, Wheels};
use shmfusion_process::ProcessContext;
use shmfusion_runtime::clock::monotonic_ns;

use crate::bad_input::BadInput;
use crate::sensor_publisher::SensorPublisher;

/// Longest device line accepted: ten fields of at most 11 characters and commas, with room.
const MAX_DEVICE_LINE_BYTES: usize = 256;

/// How long a read waits before looking at the stop request again.
const POLL_TIMEOUT_MS: u16 = 100;

/// First and longest wait before reopening a device that went away.
const FIRST_BACKOFF: Duration = Duration::from_millis(100);
const MAX_BACKOFF: Duration = Duration::from_secs(2);

/// Turns lines into records, by format.
pub enum Decoder {
    Device(shmfusion_formats::DeviceScale),
    Nmea(FixAssembler),
    Encoders(EncoderLines),
}

impl Decoder {
    /// The decoder of `format`; encoder lines are read with `wheels`.
    pub fn new(format: &SerialFormat, wheels: Wheels) -> Self {
        match format {
            SerialFormat::Device(scale) => Decoder::Device(*scale),
            SerialFormat::Nmea => Decoder::Nmea(FixAssembler::new(NmeaSettings::default())),
            SerialFormat::Encoders => Decoder::Encoders(EncoderLines::new(wheels)),
        }
    }

    /// Longest line the format allows (NMEA's 82 bytes include the CR LF).
    pub fn max_line_bytes(&self) -> usize {
        match self {
            Decoder::Device(_) => MAX_DEVICE_LINE_BYTES,
            Decoder::Nmea(_) => MAX_SENTENCE_BYTES,
            Decoder::Encoders(_) => MAX_ENCODER_LINE_BYTES,
        }
    }

    /// The records of one line, stamped `t_ns`: an IMU and a magnetometer sample for a device
    /// line, a fix when an NMEA sentence completes one, an odometry sample per encoder line.
    pub fn decode(&mut self, line: &str, t_ns: u64) -> Result<Vec<SensorSample>, LineError> {
        let mut records = match self {
            Decoder::Device(scale) => {
                let reading = parse_line(line, scale)?;
                vec![
                    SensorSample::Imu(reading.imu),
                    SensorSample::Magnetometer(reading.mag),
                ]
            }
            Decoder::Nmea(assembler) => {
                let sentence = parse_sentence(line)?;
                assembler
                    .push(&sentence)
                    .map(SensorSample::Gnss)
                    .into_iter()
                    .collect()
            }
            Decoder::Encoders(lines) => {
                let line = parse_encoder_line(line)?;
                vec![SensorSample::Odometry(lines.push(line, t_ns))]
            }
        };
        for record in &mut records {
            record.header_mut().sample_ns = t_ns;
        }
        Ok(records)
    }
}

/// What ended a session with the device.
enum Ended {
    Stop,
    /// The device went away; the reason is for the log.
    Gone(String),
}

/// Counters of the whole run, for the final report.
#[derive(Default)]
struct Totals {
    lines: u64,
    reopens: u64,
    bad: BadInput,
}

/// Reads the device of `settings` until stopped; `wheels` is an odometry sensor's geometry.
pub fn run(
    context: ProcessContext,
    kind: SensorKind,
    settings: &SerialSettings,
    wheels: Option<Wheels>,
) -> anyhow::Result<()> {
    let mut publisher = SensorPublisher::create(&context.bus, kind, None)?;
    let mut decoder = Decoder::new(&settings.format, wheels.unwrap_or_default());
    let mut splitter = LineSplitter::new(decoder.max_line_bytes());
    tracing::info!(
        service = publisher.service(),
        path = %settings.path.display(),
        baud = settings.baud,
        format = settings.format.name(),
        "reading serial device"
    );
    let mut totals = Totals::default();
    let mut backoff = FIRST_BACKOFF;
    let mut opened_before = false;
    context.ready();
    while !context.should_stop() {
        let fd = match tty::open_raw(&settings.path, settings.baud) {
            Ok(fd) => fd,
            Err(e) => {
                tracing::warn!(retry_in_ms = backoff.as_millis() as u64, "{e:#}");
                sleep_unless_stopped(&context, backoff);
                backoff = (backoff * 2).min(MAX_BACKOFF);
                continue;
            }
        };
        if opened_before {
            totals.reopens += 1;
            tracing::info!(path = %settings.path.display(), reopens = totals.reopens, "device reopened");
        }
        opened_before = true;
        splitter.reset();
        let before = totals.lines;
        match read_session(
            &context,
            &fd,
            &mut splitter,
            &mut decoder,
            &mut publisher,
            &mut totals,
        )? {
            Ended::Stop => break,
            Ended::Gone(reason) => {
                if totals.lines > before {
                    backoff = FIRST_BACKOFF;
                }
                tracing::warn!(
                    path = %settings.path.display(),
                    retry_in_ms = backoff.as_millis() as u64,
                    "device went away: {reason}"
                );
                drop(fd);
                sleep_unless_stopped(&context, backoff);
                backoff = (backoff * 2).min(MAX_BACKOFF);
            }
        }
    }
    tracing::info!(
        published = publisher.published(),
        lines = totals.lines,
        bad_lines = totals.bad.total(),
        bad_by_kind = %totals.bad.summary(),
        reopens = totals.reopens,
        "done"
    );
    Ok(())
}

/// Reads lines from `fd` until the device goes away or the process is to stop.
fn read_session(
    context: &ProcessContext,
    fd: &OwnedFd,
    splitter: &mut LineSplitter,
    decoder: &mut Decoder,
    publisher: &mut SensorPublisher,
    totals: &mut Totals,
) -> anyhow::Result<Ended> {
    let mut buffer = [0u8; 4096];
    loop {
        if context.should_stop() {
            return Ok(Ended::Stop);
        }
        let mut fds = [PollFd::new(fd.as_fd(), PollFlags::POLLIN)];
        match poll(&mut fds, PollTimeout::from(POLL_TIMEOUT_MS)) {
            Ok(0) | Err(Errno::EINTR) => continue,
            Ok(_) => {}
            Err(e) => return Ok(Ended::Gone(format!("poll: {e}"))),
        }
        let n = match nix::unistd::read(fd, &mut buffer) {
            Ok(0) => return Ok(Ended::Gone("end of file".to_string())),
            Ok(n) => n,
            Err(Errno::EAGAIN | Errno::EINTR) => continue,
            Err(e) => return Ok(Ended::Gone(format!("read: {e}"))),
        };
        let t_ns = monotonic_ns();
        let mut failure = None;
        splitter.push(&buffer[..n], |_, line| {
            totals.lines += 1;
            let result = match line {
                Line::Text(text) if text.trim().is_empty() => Ok(Vec::new()),
                Line::Text(text) => decoder.decode(&text, t_ns),
                Line::Overlong { bytes } => Err(LineError::line(
                    Problem::Overlong,
                    format!("line too long ({bytes} bytes)"),
                )),
                Line::Binary { bytes } => Err(LineError::line(
                    Problem::Binary,
                    format!("not a text line ({bytes} bytes)"),
                )),
            };
            match result {
                Ok(records) => {
                    for record in records {
                        if let Err(e) = publisher.publish(record) {
                            failure.get_or_insert(e);
                        }
                    }
                }
                Err(e) => totals.bad.report(e.problem, &e),
            }
        });
        if let Some(e) = failure {
            return Err(e.into());
        }
    }
}

fn sleep_unless_stopped(context: &ProcessContext, duration: Duration) {
    let until = monotonic_ns() + duration.as_nanos() as u64;
    context.sleep_until(until);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_lines_give_both_samples_stamped_at_receipt() {
        let mut decoder =
            Decoder::new(&SerialFormat::Device(Default::default()), Wheels::default());
        let records = decoder.decode("0,0,16384,0,0,0,109,0,0,999", 42).unwrap();
        assert_eq!(records.len(), 2);
        assert!(records.iter().all(|r| r.sample_ns() == 42));
        let e = decoder.decode("0,0,16384,0,0,0,109,0,0", 42).unwrap_err();
        assert_eq!(e.problem, Problem::FieldCount);
    }

    #[test]
    fn nmea_gives_a_fix_per_gga() {
        let mut decoder = Decoder::new(&SerialFormat::Nmea, Wheels::default());
        let gga = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
        let records = decoder.decode(gga, 7).unwrap();
        assert!(matches!(records.as_slice(), [SensorSample::Gnss(f)] if f.header.sample_ns == 7));
        let e = decoder.decode(&gga.replace("*47", "*48"), 8).unwrap_err();
        assert_eq!(e.problem, Problem::Checksum);
    }

    #[test]
    fn encoder_lines_give_odometry_stamped_at_receipt() {
        let wheels = Wheels::default();
        let mut decoder = Decoder::new(&SerialFormat::Encoders, wheels);
        decoder.decode("$ODO,0,0,0", 1).unwrap();
        let records = decoder.decode("$ODO,20,10,30", 2).unwrap();
        let [SensorSample::Odometry(s)] = records.as_slice() else {
            panic!("{records:?}");
        };
        assert_eq!(s.header.sample_ns, 2);
        assert!(
            s.yaw_rate_rad_s > 0.0,
            "right wheel faster turns left: {s:?}"
        );
        let e = decoder.decode("$ODO,40,x,30", 3).unwrap_err();
        assert_eq!(e.problem, Problem::Value);
    }
}

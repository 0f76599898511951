//! Wheel odometry (dissertation §1.2.3): a differential-drive robot's two encoder counts turned
//! into wheel speeds, the body's forward speed and its yaw rate, with the robot's wheel radius,
//! track and encoder resolution. One conversion for every source (the simulator, replay, a
//! serial encoder board), so they all mean the same by a count.

use shm_types::{Header, OdometrySample};

use crate::error::{LineError, Problem};
use crate::fields::Fields;

/// The geometry the counts are read with (the configuration's `wheel_radius_m`, `track_m`,
/// `ticks_per_rev`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    /// Rolling radius of each drive wheel, m.
    pub wheel_radius_m: f64,
    /// Distance between the two wheels' contact points, m.
    pub track_m: f64,
    /// Encoder counts per wheel revolution.
    pub ticks_per_rev: u32,
}

impl Default for Wheels {
    /// A small indoor robot: 50 mm wheels on a 300 mm track, 1024-count encoders.
    fn default() -> Self {
        Wheels {
            wheel_radius_m: 0.05,
            track_m: 0.30,
            ticks_per_rev: 1024,
        }
    }
}

impl Wheels {
    /// Rim travel of one count, m.
    pub fn metres_per_tick(&self) -> f64 {
        std::f64::consts::TAU * self.wheel_radius_m / self.ticks_per_rev as f64
    }

    /// The sample for counts `(left, right)` at `sample_ns`, `dt_s` after the counts
    /// `previous` (`None` for the first reading, whose speeds are zero). Counts wrap as the
    /// encoder's signed 64-bit counter does.
    pub fn sample(
        &self,
        sample_ns: u64,
        (left, right): (i64, i64),
        previous: Option<(i64, i64)>,
        dt_s: f64,
    ) -> OdometrySample {
        let (left_speed_m_s, right_speed_m_s) = match previous {
            Some((l0, r0)) if dt_s > 0.0 => {
                let k = self.metres_per_tick() / dt_s;
                (
                    left.wrapping_sub(l0) as f64 * k,
                    right.wrapping_sub(r0) as f64 * k,
                )
            }
            _ => (0.0, 0.0),
        };
        OdometrySample {
            header: Header {
                sample_ns,
                ..Default::default()
            },
            left_ticks: left,
            right_ticks: right,
            left_speed_m_s,
            right_speed_m_s,
            forward_speed_m_s: 0.5 * (left_speed_m_s + right_speed_m_s),
            yaw_rate_rad_s: (right_speed_m_s - left_speed_m_s) / self.track_m,
        }
    }
}

/// The longest encoder line accepted: the tag, a millisecond clock and two 64-bit counts.
pub const MAX_ENCODER_LINE_BYTES: usize = 80;

/// The tag an encoder board's line starts with.
pub const ENCODER_TAG: &str = "$ODO";

/// One line of a serial encoder board, `$ODO,<t_ms>,<left>,<right>`: the board's own
/// millisecond clock and the two wheels' cumulative signed counts. (No common standard exists
/// for wheel encoders on a serial line; this is the smallest one that keeps the counts and the
/// board's own interval, so that a lost line loses no distance and the host's read jitter does
/// not become speed noise.)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderLine {
    pub t_ms: u64,
    pub left: i64,
    pub right: i64,
}

const ENCODER_FIELDS: [&str; 4] = [ENCODER_TAG, "t_ms", "left", "right"];

/// Parses one encoder line (without its line end).
pub fn parse_encoder_line(line: &str) -> Result<EncoderLine, LineError> {
    let fields = Fields::split(line, &ENCODER_FIELDS)?;
    if fields.text(0) != ENCODER_TAG {
        return Err(LineError::line(
            Problem::Format,
            format!("not an encoder line (expected it to start with `{ENCODER_TAG},`)"),
        ));
    }
    let t_ms = u64::try_from(fields.integer(1)?)
        .map_err(|_| fields.error(1, "a clock reading cannot be negative"))?;
    Ok(EncoderLine {
        t_ms,
        left: fields.integer(2)?,
        right: fields.integer(3)?,
    })
}

/// Encoder lines into odometry samples, the speeds over the board's interval between lines.
#[derive(Debug, Clone)]
pub struct EncoderLines {
    wheels: Wheels,
    previous: Option<EncoderLine>,
}

impl EncoderLines {
    pub fn new(wheels: Wheels) -> Self {
        EncoderLines {
            wheels,
            previous: None,
        }
    }

    /// The sample of `line`, stamped `sample_ns`. A board clock that does not advance (the
    /// board restarted, or sent one reading twice) starts over: that sample's speeds are zero
    /// rather than a difference of counts from before the restart.
    pub fn push(&mut self, line: EncoderLine, sample_ns: u64) -> OdometrySample {
        let previous = self.previous.filter(|p| p.t_ms < line.t_ms);
        let dt_s = previous.map_or(0.0, |p| (line.t_ms - p.t_ms) as f64 * 1e-3);
        self.previous = Some(line);
        self.wheels.sample(
            sample_ns,
            (line.left, line.right),
            previous.map(|p| (p.left, p.right)),
            dt_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_become_speeds_and_a_turn() {
        let wheels = Wheels::default();
        let per_rev = wheels.ticks_per_rev as i64;
        // In 1 s the left wheel turns once, the right twice: rims 0.314 and 0.628 m/s.
        let s = wheels.sample(2_000_000_000, (per_rev, 2 * per_rev), Some((0, 0)), 1.0);
        let rim = std::f64::consts::TAU * 0.05;
        assert!((s.left_speed_m_s - rim).abs() < 1e-12);
        assert!((s.right_speed_m_s - 2.0 * rim).abs() < 1e-12);
        assert!((s.forward_speed_m_s - 1.5 * rim).abs() < 1e-12);
        assert!((s.yaw_rate_rad_s - rim / 0.30).abs() < 1e-12);
        let first = wheels.sample(0, (5, 5), None, 0.02);
        assert_eq!((first.forward_speed_m_s, first.left_ticks), (0.0, 5));
        // Backwards counts down.
        let back = wheels.sample(0, (-10, -10), Some((0, 0)), 0.02);
        assert!(back.forward_speed_m_s < 0.0 && back.yaw_rate_rad_s == 0.0);
    }

    #[test]
    fn encoder_lines_become_samples_over_the_boards_interval() {
        let wheels = Wheels::default();
        let per_rev = wheels.ticks_per_rev as i64;
        let mut lines = EncoderLines::new(wheels);
        let first = parse_encoder_line("$ODO,1000,0,0").unwrap();
        assert_eq!(lines.push(first, 5).forward_speed_m_s, 0.0);
        // 500 ms on the board's clock, whatever the host's stamps say: one revolution each.
        let line = parse_encoder_line("$ODO,1500,1024,1024").unwrap();
        let s = lines.push(line, 9_000_000_000);
        let rim = std::f64::consts::TAU * wheels.wheel_radius_m;
        assert!((s.forward_speed_m_s - rim / 0.5).abs() < 1e-12, "{s:?}");
        assert_eq!(s.header.sample_ns, 9_000_000_000);
        assert_eq!((s.left_ticks, s.right_ticks), (per_rev, per_rev));
        // A restarted board (clock back to 0, counts from 0) is no huge backwards speed.
        let restarted = lines.push(parse_encoder_line("$ODO,0,3,3").unwrap(), 10);
        assert_eq!(restarted.forward_speed_m_s, 0.0);
    }

    #[test]
    fn bad_encoder_lines_name_what_is_wrong() {
        let e = parse_encoder_line("$ODO,1000,0").unwrap_err();
        assert_eq!(e.problem, Problem::FieldCount);
        let e = parse_encoder_line("$GPGGA,1,2,3").unwrap_err();
        assert_eq!(e.problem, Problem::Format);
        let e = parse_encoder_line("$ODO,-5,0,0").unwrap_err();
        assert!(e.to_string().contains("t_ms (field 2)"), "{e}");
        let e = parse_encoder_line("$ODO,5,1.5,0").unwrap_err();
        assert!(e.to_string().contains("left (field 3)"), "{e}");
    }
}

//! Scripted trajectories: a TOML file of path segments for the simulator.
//!
//! ```toml
//! initial_yaw_deg = 0.0   # heading at the start, 0 = east, counter-clockwise positive
//! repeat = false          # run the segments again and again (must then end at rest)
//!
//! [[segment]]
//! duration_s = 5.0        # required, > 0
//! accel_m_s2 = 0.5        # forward acceleration along the path
//! yaw_rate_deg_s = 0.0    # rate of turn, positive left
//! roll_deg = 0.0          # peaks of smooth body excursions over the segment
//! pitch_deg = 0.0
//! yaw_deg = 0.0
//!
//! [vibration]             # optional base oscillation
//! roll_amplitude_deg = 0.0
//! pitch_amplitude_deg = 0.0
//! yaw_amplitude_deg = 0.0
//! roll_phase_deg = 0.0
//! pitch_phase_deg = 0.0
//! yaw_phase_deg = 0.0
//! angle_frequency_hz = 0.0
//! height_amplitude_m = 0.0
//! height_frequency_hz = 0.0
//! ```
//!
//! Errors read like the configuration's: `file:line: segment[2].duration_s = 0: ...`.

use std::path::Path;

use shmfusion_sim::{Segment, Trajectory, TrajectoryError, Vibration};
use toml::de::DeTable;

use crate::decode::document::{syntax_error, Document};
use crate::decode::fields::{Result, Section};
use crate::error::ConfigError;

const TOP_KEYS: &[&str] = &["initial_yaw_deg", "repeat", "segment", "vibration"];
const SEGMENT_KEYS: &[&str] = &[
    "duration_s",
    "accel_m_s2",
    "yaw_rate_deg_s",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];
const VIBRATION_KEYS: &[&str] = &[
    "roll_amplitude_deg",
    "pitch_amplitude_deg",
    "yaw_amplitude_deg",
    "roll_phase_deg",
    "pitch_phase_deg",
    "yaw_phase_deg",
    "angle_frequency_hz",
    "height_amplitude_m",
    "height_frequency_hz",
];

/// Reads the trajectory script at `path`.
pub fn load_script(path: &Path) -> std::result::Result<Trajectory, ConfigError> {
    let origin = path.display().to_string();
    let text = crate::limits::read_text(path).map_err(|err| ConfigError {
        origin: origin.clone(),
        line: None,
        key: "(file)".to_string(),
        value: origin.clone(),
        message: err.to_string(),
    })?;
    parse_script(&text, &origin)
}

/// Parses a trajectory script; `origin` names it in errors.
pub fn parse_script(text: &str, origin: &str) -> std::result::Result<Trajectory, ConfigError> {
    let doc = Document::new(text, origin);
    let tree = DeTable::parse(text).map_err(|err| syntax_error(&doc, &err))?;
    let root = Section::root(doc, tree.get_ref());
    decode(&root)
}

/// A finite number or its default.
fn finite(section: &Section<'_>, name: &str, default: f64) -> Result<f64> {
    match section.number(name)? {
        Some((field, x)) if !x.is_finite() => {
            Err(field.error(&section.doc, "must be a finite number"))
        }
        Some((_, x)) => Ok(x),
        None => Ok(default),
    }
}

/// A finite, non-negative number (amplitudes and frequencies), or 0.
fn non_negative(section: &Section<'_>, name: &str) -> Result<f64> {
    let x = finite(section, name, 0.0)?;
    match section.get(name) {
        Some(field) if x < 0.0 => Err(field.error(&section.doc, "must not be negative")),
        _ => Ok(x),
    }
}

fn decode(root: &Section<'_>) -> Result<Trajectory> {
    root.deny_unknown(TOP_KEYS, "a trajectory script")?;
    let initial_yaw = finite(root, "initial_yaw_deg", 0.0)?.to_radians();
    let repeat = root.boolean("repeat")?.is_some_and(|(_, r)| r);
    let Some(sections) = root.tables("segment")? else {
        return Err(root.missing(
            "segment",
            "a trajectory script needs at least one [[segment]]",
        ));
    };
    if sections.is_empty() {
        return Err(root.missing(
            "segment",
            "a trajectory script needs at least one [[segment]]",
        ));
    }
    let mut segments = Vec::with_capacity(sections.len());
    for section in &sections {
        section.deny_unknown(SEGMENT_KEYS, "a [[segment]]")?;
        let (field, duration_s) = section.required_number("duration_s", "for every [[segment]]")?;
        if !crate::limits::is_duration(duration_s) {
            return Err(field.error(
                &section.doc,
                format!("duration {}", crate::limits::duration_rule()),
            ));
        }
        segments.push(Segment {
            duration_s,
            accel_m_s2: finite(section, "accel_m_s2", 0.0)?,
            yaw_rate_rad_s: finite(section, "yaw_rate_deg_s", 0.0)?.to_radians(),
            roll_peak_rad: finite(section, "roll_deg", 0.0)?.to_radians(),
            pitch_peak_rad: finite(section, "pitch_deg", 0.0)?.to_radians(),
            yaw_peak_rad: finite(section, "yaw_deg", 0.0)?.to_radians(),
        });
    }
    let vibration = match root.table("vibration")? {
        None => Vibration::default(),
        Some(table) => {
            table.deny_unknown(VIBRATION_KEYS, "the [vibration] table")?;
            let angle = |name: &str| non_negative(&table, name).map(f64::to_radians);
            let phase = |name: &str| finite(&table, name, 0.0).map(f64::to_radians);
            Vibration {
                angle_amplitude_rad: [
                    angle("roll_amplitude_deg")?,
                    angle("pitch_amplitude_deg")?,
                    angle("yaw_amplitude_deg")?,
                ],
                angle_phase_rad: [
                    phase("roll_phase_deg")?,
                    phase("pitch_phase_deg")?,
                    phase("yaw_phase_deg")?,
                ],
                angle_frequency_hz: non_negative(&table, "angle_frequency_hz")?,
                height_amplitude_m: non_negative(&table, "height_amplitude_m")?,
                height_frequency_hz: non_negative(&table, "height_frequency_hz")?,
            }
        }
    };
    Trajectory::new(segments, initial_yaw, repeat, vibration).map_err(|err| match err {
        // Segment values were checked above; what is left concerns the whole script.
        TrajectoryError::RepeatSpeed { .. } => match root.get("repeat") {
            Some(field) => field.error(&root.doc, err.to_string()),
            None => root.missing("repeat", err.to_string()),
        },
        other => root.missing("segment", other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_gives_its_trajectory() {
        let text = "initial_yaw_deg = 90\n[[segment]]\nduration_s = 2\naccel_m_s2 = 1\n[[segment]]\nduration_s = 2\naccel_m_s2 = -1\n";
        let t = parse_script(text, "s.toml").unwrap();
        assert_eq!(t.cycle_s(), 4.0);
        let end = t.truth(4.0);
        // Heading north: 4 m travelled north.
        assert!((end.position_m.y - 4.0).abs() < 1e-9 && end.position_m.x.abs() < 1e-9);
    }

    #[test]
    fn errors_name_file_line_and_key() {
        let cases = [
            ("[[segment]]\nduration_s = 0\n", "s.toml:2: segment[0].duration_s = 0: duration must be a number of seconds above 0 and at most 1e9"),
            ("[[segment]]\nduration_s = 1\n[[segment]]\nduration_s = 1\nspeed = 3\n", "s.toml:5: segment[1].speed = 3: unknown key in a [[segment]]"),
            ("repeat = true\n[[segment]]\nduration_s = 1\naccel_m_s2 = 1\n", "s.toml:1: repeat = true: a repeating trajectory must end at its start speed"),
            ("initial_yaw_deg = 0\n", "s.toml: segment = (missing): a trajectory script needs at least one [[segment]]"),
            ("[[segment]]\nduration_s = 1\n[vibration]\nangle_frequency_hz = -1\n", "s.toml:4: vibration.angle_frequency_hz = -1: must not be negative"),
            ("[[segment]]\nduration_s = 1\nroll_deg = 'x'\n", "s.toml:3: segment[0].roll_deg = 'x': expected a number"),
            ("[[segment]\n", "s.toml:1: (syntax)"),
        ];
        for (text, expected) in cases {
            let message = parse_script(text, "s.toml").unwrap_err().to_string();
            assert!(
                message.starts_with(expected),
                "{message}\n  expected {expected}"
            );
        }
        let missing = load_script(Path::new("/nonexistent/s.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            missing.starts_with("/nonexistent/s.toml: (file)"),
            "{missing}"
        );
    }
}

//! The one error type of this crate.
//!
//! A configuration error is read by a person at a terminal, usually in a one-line log record, so it
//! carries exactly what is needed to fix the file: where (`origin:line`), which key (a full path
//! such as `process[2] (imu).rate_hz`), what the file said, and what is wrong with it.

use std::fmt;

/// Shown as the value of a key that the file does not contain.
pub const MISSING: &str = "(missing)";

/// One configuration problem.
///
/// `Display` renders it as a single line:
/// `{origin}:{line}: {key} = {value}: {message}`, without `:{line}` when the line is unknown.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    /// The file path, or `<embedded default>`.
    pub origin: String,
    /// 1-based line of the offending key or value, when it is in the file.
    pub line: Option<usize>,
    /// Full key path, e.g. `process[2] (imu).rate_hz`; `(file)` for I/O and `(syntax)` for TOML
    /// syntax errors.
    pub key: String,
    /// The value as written in the file, [`MISSING`] for an absent key.
    pub value: String,
    /// What is wrong, and where useful, what is expected instead.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Every part goes through `one_line`: the fields are public, and a log line must stay one
        // line whatever a caller or an I/O error put into them.
        write!(f, "{}", one_line(&self.origin))?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(
            f,
            ": {} = {}: {}",
            one_line(&self.key),
            one_line(&self.value),
            one_line(&self.message)
        )
    }
}

impl std::error::Error for ConfigError {}

/// Replaces line breaks and other control characters by spaces.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(line: Option<usize>) -> ConfigError {
        ConfigError {
            origin: "config/bad.toml".into(),
            line,
            key: "process[2].rate_hz".into(),
            value: "0".into(),
            message: "rate must be a positive number of hertz".into(),
        }
    }

    #[test]
    fn display_with_line() {
        assert_eq!(
            error(Some(12)).to_string(),
            "config/bad.toml:12: process[2].rate_hz = 0: rate must be a positive number of hertz"
        );
    }

    #[test]
    fn display_without_line() {
        assert_eq!(
            error(None).to_string(),
            "config/bad.toml: process[2].rate_hz = 0: rate must be a positive number of hertz"
        );
    }

    #[test]
    fn display_is_one_line() {
        let mut e = error(Some(1));
        e.value = "\"a\nb\"".into();
        e.message = "first\r\nsecond".into();
        assert!(!e.to_string().contains(['\n', '\r']));
    }
}

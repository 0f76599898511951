//! The one error type of this crate: where in which file, which field, what is wrong.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// The file as a whole (cannot be opened, wrong header, ...).
    File,
    /// A 1-based line of a text file.
    Line(u64),
    /// A 1-based message of an MCAP log, counted in file order.
    Message(u64),
}

/// A problem with one line or field of a line: what a line parser knows before the caller adds
/// the file and the line number. The serial driver uses it as it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", field.as_ref().map(|f| format!("{f}: ")).unwrap_or_default())]
pub struct LineError {
    /// The field, e.g. `Gz (field 6)` or `GGA latitude`; `None` when the line as a whole is wrong.
    pub field: Option<String>,
    pub message: String,
}

impl LineError {
    pub fn line(message: impl Into<String>) -> Self {
        LineError {
            field: None,
            message: message.into(),
        }
    }

    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        LineError {
            field: Some(field.into()),
            message: message.into(),
        }
    }
}

/// A problem reading a recorded file.
///
/// `Display` renders it as one line: `{path}:{line}: {field}: {message}` (or `{path}: message
/// 12: ...` for MCAP logs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatError {
    pub path: PathBuf,
    pub position: Position,
    pub field: Option<String>,
    pub message: String,
}

impl FormatError {
    pub fn file(path: &Path, message: impl Into<String>) -> Self {
        FormatError {
            path: path.to_path_buf(),
            position: Position::File,
            field: None,
            message: message.into(),
        }
    }

    /// `error` found at `position` of `path`.
    pub fn at(path: &Path, position: Position, error: LineError) -> Self {
        FormatError {
            path: path.to_path_buf(),
            position,
            field: error.field,
            message: error.message,
        }
    }
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        match self.position {
            Position::File => {}
            Position::Line(line) => write!(f, ":{line}")?,
            Position::Message(n) => write!(f, ": message {n}")?,
        }
        if let Some(field) = &self.field {
            write!(f, ": {}", one_line(field))?;
        }
        write!(f, ": {}", one_line(&self.message))
    }
}

impl std::error::Error for FormatError {}

/// Replaces control characters, so that text from a file cannot break a log line.
pub(crate) fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// At most `max` characters of `text` with control characters replaced, for quoting input.
pub(crate) fn quote(text: &str, max: usize) -> String {
    let mut out: String = one_line(text).chars().take(max).collect();
    if text.chars().count() > max {
        out.push_str("...");
    }
    format!("`{out}`")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_line_and_field() {
        let e = FormatError::at(
            Path::new("a.csv"),
            Position::Line(7),
            LineError::field("Gyroscope X (deg/s)", "not a number: `x`"),
        );
        assert_eq!(
            e.to_string(),
            "a.csv:7: Gyroscope X (deg/s): not a number: `x`"
        );
        let e = FormatError::at(
            Path::new("b.mcap"),
            Position::Message(3),
            LineError::line("bad\nJSON"),
        );
        assert_eq!(e.to_string(), "b.mcap: message 3: bad JSON");
        assert_eq!(
            FormatError::file(Path::new("c"), "gone").to_string(),
            "c: gone"
        );
    }

    #[test]
    fn quotes_are_short_and_one_line() {
        assert_eq!(quote("a\u{0}b", 10), "`a b`");
        assert_eq!(quote("abcdef", 3), "`abc...`");
    }
}

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{FixedName, Header};

/// Bytes of a [`LogLine`]'s message; a longer message is cut on a character boundary.
pub const LOG_MESSAGE_BYTES: usize = 448;
/// Bytes of a [`LogLine`]'s source file name; a longer path keeps its end.
pub const LOG_FILE_BYTES: usize = 64;

/// How severe a [`LogLine`] is (the `tracing` levels).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    Trace = 0,
    Debug = 1,
    Info = 2,
    Warn = 3,
    Error = 4,
}

impl LogLevel {
    pub const ALL: [LogLevel; 5] = [
        LogLevel::Trace,
        LogLevel::Debug,
        LogLevel::Info,
        LogLevel::Warn,
        LogLevel::Error,
    ];

    /// The level of a number, `None` for one that is no level.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|l| *l as u32 == code)
    }

    /// The level's name as `tracing` prints it: `TRACE` … `ERROR`.
    pub const fn name(self) -> &'static str {
        match self {
            LogLevel::Trace => "TRACE",
            LogLevel::Debug => "DEBUG",
            LogLevel::Info => "INFO",
            LogLevel::Warn => "WARN",
            LogLevel::Error => "ERROR",
        }
    }
}

/// One line of a process's log (its `tracing` output), as `shmfusion up` relays it: so that the
/// logger records the processes' logs beside their data and the live view shows them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("shmfusion/v3/LogLine")]
pub struct LogLine {
    /// `sample_ns`: when the line was logged (or, if its process did not say, received).
    pub header: Header,
    /// The process that logged it (its configured name; `up` for the supervisor itself).
    pub process: FixedName,
    /// A [`LogLevel`] as its number.
    pub level: u32,
    /// Line in `file` that logged it (0: unknown).
    pub line: u32,
    /// Source file that logged it, zero-padded UTF-8 (empty: unknown).
    pub file: [u8; LOG_FILE_BYTES],
    /// The message with its fields (`key=value …`), zero-padded UTF-8.
    pub message: [u8; LOG_MESSAGE_BYTES],
}

impl Default for LogLine {
    fn default() -> Self {
        Self {
            header: Header::default(),
            process: FixedName::default(),
            level: LogLevel::Info as u32,
            line: 0,
            file: [0; LOG_FILE_BYTES],
            message: [0; LOG_MESSAGE_BYTES],
        }
    }
}

impl LogLine {
    pub fn new(process: &str, level: LogLevel, message: &str) -> Self {
        let mut line = Self {
            process: FixedName::new(process),
            level: level as u32,
            ..Default::default()
        };
        store_text(&mut line.message, message, false);
        line
    }

    /// Sets the source location; a file name too long keeps its end (the part that says most).
    pub fn with_location(mut self, file: &str, line: u32) -> Self {
        store_text(&mut self.file, file, true);
        self.line = line;
        self
    }

    pub fn message(&self) -> &str {
        read_text(&self.message)
    }

    pub fn file(&self) -> &str {
        read_text(&self.file)
    }
}

/// A [`LogLine`] as serde sees it: its texts as strings (serde derives no arrays this long),
/// for the network bridge's wire forms.
#[derive(Serialize, Deserialize)]
struct LogLineFields<'a> {
    header: Header,
    process: FixedName,
    level: u32,
    line: u32,
    #[serde(borrow)]
    file: std::borrow::Cow<'a, str>,
    #[serde(borrow)]
    message: std::borrow::Cow<'a, str>,
}

impl Serialize for LogLine {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        LogLineFields {
            header: self.header,
            process: self.process,
            level: self.level,
            line: self.line,
            file: self.file().into(),
            message: self.message().into(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for LogLine {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let fields = LogLineFields::deserialize(d)?;
        let mut line = LogLine {
            header: fields.header,
            process: fields.process,
            level: fields.level,
            line: fields.line,
            ..Default::default()
        };
        store_text(&mut line.file, &fields.file, true);
        store_text(&mut line.message, &fields.message, false);
        Ok(line)
    }
}

/// Stores `text` zero-padded in `buffer`, cut on a character boundary: at its end, or with
/// `keep_end` at its start.
fn store_text(buffer: &mut [u8], text: &str, keep_end: bool) {
    buffer.fill(0);
    let n = buffer.len();
    let piece = if text.len() <= n {
        text
    } else if keep_end {
        let mut start = text.len() - n;
        while !text.is_char_boundary(start) {
            start += 1;
        }
        &text[start..]
    } else {
        let mut end = n;
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        &text[..end]
    };
    buffer[..piece.len()].copy_from_slice(piece.as_bytes());
}

/// The text of a zero-padded buffer; bytes that are not UTF-8 (a corrupt sample) end it.
fn read_text(buffer: &[u8]) -> &str {
    let len = buffer.iter().position(|b| *b == 0).unwrap_or(buffer.len());
    match core::str::from_utf8(&buffer[..len]) {
        Ok(s) => s,
        Err(e) => core::str::from_utf8(&buffer[..e.valid_up_to()]).unwrap_or(""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_texts_are_cut_on_character_boundaries() {
        let long = "é".repeat(300);
        let line = LogLine::new("imu", LogLevel::Warn, &long).with_location(&long, 7);
        assert_eq!(line.message().len(), LOG_MESSAGE_BYTES);
        assert!(line.file().len() <= LOG_FILE_BYTES && line.file().len() >= LOG_FILE_BYTES - 1);
        assert_eq!(line.file(), &long[long.len() - line.file().len()..]);
        let short = LogLine::new("imu", LogLevel::Info, "ready");
        assert_eq!(
            (short.message(), short.file(), short.line),
            ("ready", "", 0)
        );
        assert_eq!(LogLevel::from_code(short.level), Some(LogLevel::Info));
        assert_eq!(LogLevel::from_code(9), None);
    }
}

//! A text file read line by line into records, in bounded memory.

use std::collections::VecDeque;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{FormatError, LineError, Position};
use crate::lines::{Line, LineSplitter};
use crate::record::Record;

/// Longest line a text format accepts. The longest legitimate one (an x-io row) is about 110
/// bytes; anything near this limit is not sensor data.
pub const MAX_LINE_BYTES: usize = 1024;

/// How many bytes are read from the file at once.
const READ_CHUNK: usize = 64 * 1024;

/// One text format: turns a line into zero or more records.
pub trait LineFormat {
    fn parse(&mut self, line: &str, out: &mut VecDeque<Record>) -> Result<(), LineError>;
}

/// The records of a text file, in file order. A bad line gives one `Err` and reading goes on
/// with the next line; an I/O error ends the iteration after its `Err`.
pub struct TextFile<R, F> {
    path: PathBuf,
    reader: R,
    format: F,
    splitter: LineSplitter,
    pending: VecDeque<Result<Record, FormatError>>,
    records: VecDeque<Record>,
    buffer: Vec<u8>,
    done: bool,
}

impl<F: LineFormat> TextFile<File, F> {
    pub fn open(path: &Path, format: F) -> Result<Self, FormatError> {
        let file =
            File::open(path).map_err(|e| FormatError::file(path, format!("cannot open: {e}")))?;
        Ok(Self::new(path, file, format))
    }
}

impl<R: Read, F: LineFormat> TextFile<R, F> {
    /// Reads `reader`, reporting errors under the name `path`.
    pub fn new(path: &Path, reader: R, format: F) -> Self {
        TextFile {
            path: path.to_path_buf(),
            reader,
            format,
            splitter: LineSplitter::new(MAX_LINE_BYTES),
            pending: VecDeque::new(),
            records: VecDeque::new(),
            buffer: vec![0; READ_CHUNK],
            done: false,
        }
    }

    fn fill(&mut self) {
        let read = loop {
            match self.reader.read(&mut self.buffer) {
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                other => break other,
            }
        };
        let TextFile {
            path,
            format,
            splitter,
            pending,
            records,
            buffer,
            ..
        } = self;
        let mut handle = |number: u64, line: Line| {
            let result = match line {
                Line::Text(text) if text.trim().is_empty() => Ok(()),
                Line::Text(text) => format.parse(&text, records),
                Line::Overlong { bytes } => Err(LineError::line(format!(
                    "line too long ({bytes} bytes, at most {MAX_LINE_BYTES})"
                ))),
                Line::Binary { bytes } => Err(LineError::line(format!(
                    "not a text line ({bytes} bytes of binary data)"
                ))),
            };
            pending.extend(records.drain(..).map(Ok));
            if let Err(e) = result {
                pending.push_back(Err(FormatError::at(path, Position::Line(number), e)));
            }
        };
        match read {
            Ok(0) => {
                splitter.finish(&mut handle);
                self.done = true;
            }
            Ok(n) => splitter.push(&buffer[..n], &mut handle),
            Err(e) => {
                let line = Position::Line(splitter.line_number() + 1);
                pending.push_back(Err(FormatError::at(
                    path,
                    line,
                    LineError::line(format!("read error: {e}")),
                )));
                self.done = true;
            }
        }
    }
}

impl<R: Read, F: LineFormat> Iterator for TextFile<R, F> {
    type Item = Result<Record, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        while self.pending.is_empty() && !self.done {
            self.fill();
        }
        self.pending.pop_front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::xio::{XioFormat, COLUMNS};

    #[test]
    fn bad_lines_are_reported_and_skipped() {
        let text = format!(
            "{}\n0,1,2,3,4,5,6,7,8,9\n0.01,x,2,3,4,5,6,7,8,9\n\n\x00\x01\n{}\n0.02,1,2,3,4,5,6,7,8,9",
            COLUMNS.join(","),
            "9".repeat(2000)
        );
        let items: Vec<_> =
            TextFile::new(Path::new("t.csv"), text.as_bytes(), XioFormat::default()).collect();
        let errors: Vec<String> = items
            .iter()
            .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
            .collect();
        assert_eq!(items.iter().filter(|r| r.is_ok()).count(), 4);
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(
            errors[0].starts_with("t.csv:3: Gyroscope X"),
            "{}",
            errors[0]
        );
        assert!(
            errors[1].starts_with("t.csv:5: not a text line"),
            "{}",
            errors[1]
        );
        assert!(
            errors[2].starts_with("t.csv:6: line too long"),
            "{}",
            errors[2]
        );
    }
}

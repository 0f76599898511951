//! A text file read line by line into records, in bounded memory.

use std::collections::VecDeque;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{FormatError, LineError, Position, Problem};
use crate::lines::{Line, LineSplitter};
use crate::record::SensorSample;
use crate::time_step::{Step, TimeSteps};

/// Longest line a text format accepts. The longest legitimate one (an x-io row) is about 110
/// bytes; anything near this limit is not sensor data.
pub const MAX_LINE_BYTES: usize = 1024;

/// How many bytes are read from the file at once.
const READ_CHUNK: usize = 64 * 1024;

/// A file whose first this many non-empty lines give no record at all is not of the format
/// (garbage, or another format): reading stops there instead of reporting every line.
pub const MAX_LEADING_BAD_LINES: u64 = 16;

/// One text format: turns a line into zero or more records.
pub trait LineFormat {
    fn parse(&mut self, line: &str, out: &mut VecDeque<SensorSample>) -> Result<(), LineError>;

    /// After an error of [`LineFormat::parse`]: true when nothing more can be read (the file
    /// is not of this format at all, e.g. a wrong header).
    fn gave_up(&self) -> bool {
        false
    }
}

/// The records of a text file, in file order. A bad line gives one `Err` and reading goes on
/// with the next line; an I/O error ends the iteration after its `Err`.
pub struct TextFile<R, F> {
    path: PathBuf,
    reader: R,
    format: F,
    splitter: LineSplitter,
    pending: VecDeque<Result<SensorSample, FormatError>>,
    records: VecDeque<SensorSample>,
    buffer: Vec<u8>,
    steps: TimeSteps,
    /// Records accepted and non-empty lines that gave none, while no record came yet.
    accepted: u64,
    leading_bad: u64,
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
            steps: TimeSteps::default(),
            accepted: 0,
            leading_bad: 0,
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
            steps,
            accepted,
            leading_bad,
            done,
            ..
        } = self;
        let mut handle = |number: u64, line: Line| {
            if *done {
                return;
            }
            let result = match line {
                Line::Text(text) if text.trim().is_empty() => return,
                Line::Text(text) => format.parse(&text, records),
                Line::Overlong { bytes } => Err(LineError::line(
                    Problem::Overlong,
                    format!("line too long ({bytes} bytes, at most {MAX_LINE_BYTES})"),
                )),
                Line::Binary { bytes } => Err(LineError::line(
                    Problem::Binary,
                    format!("not a text line ({bytes} bytes of binary data)"),
                )),
            };
            let at = |e: LineError| Err(FormatError::at(path, Position::Line(number), e));
            for record in records.drain(..) {
                match steps.check(&record) {
                    Step::Accept => {
                        *accepted += 1;
                        pending.push_back(Ok(record));
                    }
                    Step::Refuse(e) => pending.push_back(at(e)),
                    Step::Stop(e) => {
                        pending.push_back(at(e));
                        *done = true;
                        return;
                    }
                }
            }
            if let Err(e) = result {
                pending.push_back(at(e));
                if format.gave_up() {
                    *done = true;
                    return;
                }
                if *accepted == 0 {
                    *leading_bad += 1;
                    if *leading_bad >= MAX_LEADING_BAD_LINES {
                        pending.push_back(at(LineError::line(
                            Problem::Format,
                            format!(
                                "the first {MAX_LEADING_BAD_LINES} lines hold no sample: not \
                                 this format; reading stops"
                            ),
                        )));
                        *done = true;
                    }
                }
            }
        };
        match read {
            Ok(0) => {
                splitter.finish(&mut handle);
                *done = true;
            }
            Ok(n) => splitter.push(&buffer[..n], &mut handle),
            Err(e) if !*done => {
                let line = Position::Line(splitter.line_number() + 1);
                pending.push_back(Err(FormatError::at(
                    path,
                    line,
                    LineError::line(Problem::Format, format!("read error: {e}")),
                )));
                *done = true;
            }
            Err(_) => {}
        }
    }
}

impl<R: Read, F: LineFormat> Iterator for TextFile<R, F> {
    type Item = Result<SensorSample, FormatError>;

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

    fn read(text: &str) -> (usize, Vec<String>) {
        let items: Vec<_> =
            TextFile::new(Path::new("t.csv"), text.as_bytes(), XioFormat::default()).collect();
        let errors = items
            .iter()
            .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
            .collect();
        (items.iter().filter(|r| r.is_ok()).count(), errors)
    }

    fn xio_rows(times: &[f64]) -> String {
        let mut text = COLUMNS.join(",");
        for t in times {
            text.push_str(&format!("\n{t},1,2,3,0,0,1,7,8,9"));
        }
        text
    }

    #[test]
    fn a_time_jump_is_refused_at_its_line_not_bridged() {
        // One stamp of a 100 Hz file jumped to 1e5 s: that row alone is refused.
        let times: Vec<f64> = (0..10)
            .map(|i| if i == 5 { 1e5 } else { i as f64 * 0.01 })
            .collect();
        let (ok, errors) = read(&xio_rows(&times));
        assert_eq!(ok, 2 * 9);
        assert_eq!(errors.len(), 2, "{errors:?}"); // its imu and its magnetometer sample
        assert!(
            errors[0].starts_with("t.csv:7: imu sample time 100000.000000 s"),
            "{}",
            errors[0]
        );
        // The recording itself jumps (8e6 s, then on from there): reading stops at the jump.
        let times: Vec<f64> = (0..10)
            .map(|i| {
                if i < 5 {
                    i as f64 * 0.01
                } else {
                    8e6 + i as f64 * 0.01
                }
            })
            .collect();
        let (ok, errors) = read(&xio_rows(&times));
        assert_eq!(ok, 2 * 5);
        assert!(
            errors.last().unwrap().contains("reading stops"),
            "{errors:?}"
        );
        assert!(errors.len() <= 4, "{errors:?}");
    }

    #[test]
    fn not_this_format_stops_at_once() {
        // A wrong header: one error, nothing read.
        let (ok, errors) = read("t_ns,channel,source\n1,imu,a\n2,imu,a\n");
        assert_eq!((ok, errors.len()), (0, 1), "{errors:?}");
        assert!(
            errors[0].starts_with("t.csv:1: not an x-io sensor CSV"),
            "{}",
            errors[0]
        );
        // Garbage after a right header: at most MAX_LEADING_BAD_LINES errors, then it stops.
        let garbage = format!("{}\n{}", COLUMNS.join(","), "x,y\n".repeat(10_000));
        let (ok, errors) = read(&garbage);
        assert_eq!(ok, 0);
        assert_eq!(errors.len() as u64, MAX_LEADING_BAD_LINES + 1);
        assert!(errors.last().unwrap().contains("not this format"));
    }
}

//! Splitting a byte stream into bounded text lines.
//!
//! Both the file readers and the serial driver get bytes in arbitrary pieces and must never hold
//! an unbounded line in memory (a device spewing garbage without a newline, a binary file given
//! by mistake). A [`LineSplitter`] takes pieces as they come and hands out complete lines; a line
//! longer than its limit is reported once as overlong and skipped up to its newline.
//!
//! `BufRead::lines` would do the splitting, but neither bounds the length nor survives bytes that
//! are not UTF-8, which is exactly what a serial line delivers after a baud-rate mismatch.

/// One line out of the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Line {
    /// A complete line, without its `\n` or `\r\n`.
    Text(String),
    /// A line longer than the limit; its bytes were dropped. `bytes` is how many were seen.
    Overlong { bytes: usize },
    /// A line that is not text: not UTF-8, or holding control characters other than tab.
    Binary { bytes: usize },
}

/// Cuts a stream into lines of at most `max_bytes` bytes each.
#[derive(Debug)]
pub struct LineSplitter {
    max_bytes: usize,
    buffer: Vec<u8>,
    /// Bytes of the current line seen so far when it is already known to be overlong.
    overlong: Option<usize>,
    lines: u64,
}

impl LineSplitter {
    pub fn new(max_bytes: usize) -> Self {
        LineSplitter {
            max_bytes,
            buffer: Vec::with_capacity(max_bytes.min(4096)),
            overlong: None,
            lines: 0,
        }
    }

    /// How many lines were completed so far: the 1-based number of the last one handed out.
    pub fn line_number(&self) -> u64 {
        self.lines
    }

    /// Feeds `bytes`; calls `f(line_number, line)` for every line completed by them.
    pub fn push(&mut self, bytes: &[u8], mut f: impl FnMut(u64, Line)) {
        let mut rest = bytes;
        while !rest.is_empty() {
            match rest.iter().position(|&b| b == b'\n') {
                Some(end) => {
                    self.take(&rest[..end]);
                    rest = &rest[end + 1..];
                    let line = self.finish_line();
                    f(self.lines, line);
                }
                None => {
                    self.take(rest);
                    rest = &[];
                }
            }
        }
    }

    /// Ends the stream: a last line without a newline is handed out too.
    pub fn finish(&mut self, f: impl FnOnce(u64, Line)) {
        if !self.buffer.is_empty() || self.overlong.is_some() {
            let line = self.finish_line();
            f(self.lines, line);
        }
    }

    /// Drops a partial line, e.g. after the device went away mid-line.
    pub fn reset(&mut self) {
        self.buffer.clear();
        self.overlong = None;
    }

    fn take(&mut self, piece: &[u8]) {
        if let Some(seen) = &mut self.overlong {
            *seen += piece.len();
        } else if self.buffer.len() + piece.len() > self.max_bytes {
            self.overlong = Some(self.buffer.len() + piece.len());
            self.buffer.clear();
        } else {
            self.buffer.extend_from_slice(piece);
        }
    }

    fn finish_line(&mut self) -> Line {
        self.lines += 1;
        if let Some(bytes) = self.overlong.take() {
            return Line::Overlong { bytes };
        }
        if self.buffer.last() == Some(&b'\r') {
            self.buffer.pop();
        }
        let bytes = self.buffer.len();
        let line = match std::str::from_utf8(&self.buffer) {
            Ok(text) if !text.chars().any(|c| c.is_control() && c != '\t') => {
                Line::Text(text.to_string())
            }
            _ => Line::Binary { bytes },
        };
        self.buffer.clear();
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(pieces: &[&[u8]], max: usize) -> Vec<(u64, Line)> {
        let mut splitter = LineSplitter::new(max);
        let mut out = Vec::new();
        for piece in pieces {
            splitter.push(piece, |n, line| out.push((n, line)));
        }
        splitter.finish(|n, line| out.push((n, line)));
        out
    }

    #[test]
    fn lines_across_pieces_and_crlf() {
        let out = split(&[b"ab", b"c\r\nde", b"f\n", b"last"], 16);
        assert_eq!(
            out,
            vec![
                (1, Line::Text("abc".into())),
                (2, Line::Text("def".into())),
                (3, Line::Text("last".into())),
            ]
        );
    }

    #[test]
    fn overlong_lines_are_skipped_to_their_newline() {
        let out = split(&[b"0123456789", b"abcdef\nok\n"], 8);
        assert_eq!(
            out,
            vec![
                (1, Line::Overlong { bytes: 16 }),
                (2, Line::Text("ok".into()))
            ]
        );
    }

    #[test]
    fn binary_is_not_text() {
        let out = split(&[b"\xff\xfe\x00\n", b"a\x07b\n", b"tab\there\n"], 64);
        assert_eq!(out[0], (1, Line::Binary { bytes: 3 }));
        assert_eq!(out[1], (2, Line::Binary { bytes: 3 }));
        assert_eq!(out[2], (3, Line::Text("tab\there".into())));
    }

    #[test]
    fn reset_drops_a_partial_line() {
        let mut splitter = LineSplitter::new(8);
        let mut out = Vec::new();
        splitter.push(b"half", |n, l| out.push((n, l)));
        splitter.reset();
        splitter.push(b"new\n", |n, l| out.push((n, l)));
        assert_eq!(out, vec![(1, Line::Text("new".into()))]);
    }
}

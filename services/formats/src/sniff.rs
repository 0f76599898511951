//! What a file holds, told from its first bytes rather than its name: an MCAP log by its
//! magic, a text format by its first non-empty line.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::error::{quote, FormatError, LineError, Position, Problem};

/// How many bytes are looked at.
const SNIFF_BYTES: usize = 4096;

/// The start of every MCAP file.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// What [`sniff`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Content {
    Mcap,
    /// The x-io header line.
    Xio,
    /// A device line, or its column names (`Ax,Ay,...`).
    Device,
    /// An NMEA sentence.
    Nmea,
    /// Another text file: its first non-empty line (within the first 4 KiB), for the caller
    /// to recognise or to quote.
    Text(String),
    /// Neither an MCAP log nor text.
    Binary,
}

/// Looks at the start of `path`. An empty file (or one of blank lines only) is an error at line
/// 1, as is a file that cannot be opened.
pub fn sniff(path: &Path) -> Result<Content, FormatError> {
    let mut file =
        File::open(path).map_err(|e| FormatError::file(path, format!("cannot open: {e}")))?;
    let mut head = Vec::with_capacity(SNIFF_BYTES);
    file.by_ref()
        .take(SNIFF_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| FormatError::file(path, format!("cannot read: {e}")))?;
    Ok(match content(&head) {
        Some(content) => content,
        None => {
            return Err(FormatError::at(
                path,
                Position::Line(1),
                LineError::line(Problem::Format, "empty file: no samples"),
            ))
        }
    })
}

/// What `head` (the first bytes of a file) is; `None` when it is empty or blank.
pub fn content(head: &[u8]) -> Option<Content> {
    if head.starts_with(MCAP_MAGIC) {
        return Some(Content::Mcap);
    }
    let head = head.strip_prefix("\u{feff}".as_bytes()).unwrap_or(head);
    // The head may end inside a character or a line: only complete lines count, and the first
    // non-empty one decides.
    let text = match std::str::from_utf8(head) {
        Ok(text) => text,
        Err(e) if e.error_len().is_none() => std::str::from_utf8(&head[..e.valid_up_to()]).ok()?,
        Err(_) => return Some(Content::Binary),
    };
    let Some(line) = text.lines().map(str::trim).find(|l| !l.is_empty()) else {
        return (!head.is_empty() && head.iter().any(|b| !b.is_ascii_whitespace()))
            .then_some(Content::Binary);
    };
    if line.chars().any(|c| c.is_control() && c != '\t') {
        return Some(Content::Binary);
    }
    Some(if crate::xio::is_header(line) {
        Content::Xio
    } else if line.starts_with('$') {
        Content::Nmea
    } else if crate::device::is_device_line(line) {
        Content::Device
    } else {
        Content::Text(line.to_string())
    })
}

/// The error for a file whose content is none of the formats a reader takes: `expected` names
/// them.
pub fn unknown(path: &Path, content: &Content, expected: &str) -> FormatError {
    let found = match content {
        Content::Binary => "binary data without the MCAP magic".to_string(),
        Content::Text(line) => format!("the first line is {}", quote(line, 60)),
        other => format!("{other:?}"),
    };
    FormatError::at(
        path,
        Position::Line(1),
        LineError::line(
            Problem::Format,
            format!("not a recording of a known format: {found}; expected {expected}"),
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_told_by_content() {
        assert_eq!(content(b"\x89MCAP0\r\n\x01rest"), Some(Content::Mcap));
        let xio = crate::xio::COLUMNS.join(",");
        assert_eq!(
            content(format!("\n{xio}\n0,1").as_bytes()),
            Some(Content::Xio)
        );
        assert_eq!(
            content(b"Ax,Ay,Az,Gx,Gy,Gz,Mx,My,Mz,time\n"),
            Some(Content::Device)
        );
        assert_eq!(
            content(b"1,2,16384,3,4,5,6,7,8,100\n"),
            Some(Content::Device)
        );
        assert_eq!(content(b"$GPGGA,1,2*00\n"), Some(Content::Nmea));
        assert_eq!(
            content(b"t_ns,channel\n"),
            Some(Content::Text("t_ns,channel".into()))
        );
        assert_eq!(content(b"\x00\x01\x02garbage"), Some(Content::Binary));
        assert_eq!(content(b"\xff\xfe\xfd"), Some(Content::Binary));
        assert_eq!(content(b""), None);
        assert_eq!(content(b" \n\r\n"), None);
        // A head cut inside a character still reads.
        assert_eq!(
            content("a,b\nµ".as_bytes().split_last().unwrap().1),
            Some(Content::Text("a,b".into()))
        );
    }
}

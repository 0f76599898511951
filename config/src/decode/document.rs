//! The text being parsed, and how to point into it.
//!
//! The TOML parser reports byte ranges; people want line numbers and the text they wrote. This
//! module is the one place that turns the former into the latter, defensively: a range from the
//! parser is never trusted to lie on a character boundary or inside the text.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::error::ConfigError;

/// Longest value text quoted in an error; a whole inline table would drown the message.
const MAX_SNIPPET_CHARS: usize = 60;

/// The configuration text together with the name it is reported under.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Document<'a> {
    pub text: &'a str,
    pub origin: &'a str,
}

impl<'a> Document<'a> {
    pub fn new(text: &'a str, origin: &'a str) -> Self {
        Document { text, origin }
    }

    /// 1-based line of a byte offset; offsets past the end count as the last line.
    pub fn line_of(&self, offset: usize) -> usize {
        let bytes = self.text.as_bytes();
        let end = offset.min(bytes.len());
        bytes[..end].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// The text of `span` as it appears in the file, cut to its first line and a readable length.
    pub fn snippet(&self, span: Range<usize>) -> String {
        let text = self.text.get(span).unwrap_or("");
        shorten(text)
    }

    /// The whole line holding `offset`, trimmed, for errors whose span covers nothing useful.
    pub fn line_text(&self, offset: usize) -> String {
        let offset = offset.min(self.text.len());
        let bytes = self.text.as_bytes();
        let start = bytes[..offset]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let end = bytes[offset..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| offset + i);
        shorten(self.text.get(start..end).unwrap_or(""))
    }

    /// A path the file names (a trajectory script, a polling program): a relative one is taken
    /// from the configuration file's directory, so a configuration and its files move together
    /// (the embedded default has no directory: then from the working directory).
    pub fn resolve(&self, name: &str) -> PathBuf {
        let path = Path::new(name);
        if path.is_absolute() || self.origin.starts_with('<') {
            return path.to_path_buf();
        }
        Path::new(self.origin)
            .parent()
            .map_or_else(|| path.to_path_buf(), |dir| dir.join(path))
    }

    /// An error located at a line (or nowhere).
    pub fn error(
        &self,
        line: Option<usize>,
        key: impl Into<String>,
        value: impl Into<String>,
        message: impl Into<String>,
    ) -> ConfigError {
        ConfigError {
            origin: self.origin.to_string(),
            line,
            key: key.into(),
            value: value.into(),
            message: message.into(),
        }
    }
}

/// First line of `text`, trimmed, at most [`MAX_SNIPPET_CHARS`] characters (then `...`).
fn shorten(text: &str) -> String {
    let first = text.lines().next().unwrap_or("").trim();
    let multi_line = first.len() < text.trim().len();
    let mut out: String = first.chars().take(MAX_SNIPPET_CHARS).collect();
    if multi_line || first.chars().count() > MAX_SNIPPET_CHARS {
        out.push_str("...");
    }
    out
}

/// A TOML syntax error, located by the parser's span.
///
/// The value shown is the whole offending line: the parser's span is often a fragment (`.0` of
/// `200.0.0`), which is hard to recognise on its own.
pub(crate) fn syntax_error(doc: &Document<'_>, err: &toml::de::Error) -> ConfigError {
    let message = err.message().lines().next().unwrap_or("invalid TOML");
    // toml says "..., expected nothing" when nothing may follow; that adds no information.
    let message = message
        .strip_suffix(", expected nothing")
        .unwrap_or(message);
    let Some(span) = err.span() else {
        return doc.error(None, "(syntax)", "(unknown)", message);
    };
    let mut value = doc.line_text(span.start);
    if value.is_empty() {
        value = "(empty line)".to_string();
    }
    doc.error(Some(doc.line_of(span.start)), "(syntax)", value, message)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "a = 1\nb = \"two\"\n\nc = [\n  3,\n]\n";

    #[test]
    fn lines_are_one_based() {
        let doc = Document::new(TEXT, "t");
        assert_eq!(doc.line_of(0), 1);
        assert_eq!(doc.line_of(6), 2);
        assert_eq!(doc.line_of(TEXT.find('c').unwrap()), 4);
        assert_eq!(doc.line_of(10_000), 7);
    }

    #[test]
    fn snippets_are_short_and_single_line() {
        let doc = Document::new(TEXT, "t");
        let start = TEXT.find('"').unwrap();
        assert_eq!(doc.snippet(start..start + 5), "\"two\"");
        let open = TEXT.find('[').unwrap();
        assert_eq!(doc.snippet(open..TEXT.len()), "[...");
        assert_eq!(doc.snippet(3..1_000), "");
        let long = "x".repeat(100);
        assert_eq!(shorten(&long).chars().count(), MAX_SNIPPET_CHARS + 3);
    }

    #[test]
    fn snippet_of_a_split_character_is_empty_not_a_panic() {
        let doc = Document::new("µ = 1", "t");
        assert_eq!(doc.snippet(1..2), "");
    }

    #[test]
    fn line_text_finds_the_whole_line() {
        let doc = Document::new(TEXT, "t");
        assert_eq!(doc.line_text(8), "b = \"two\"");
        assert_eq!(doc.line_text(TEXT.len()), "");
    }
}

//! Reading the comma-separated fields of one text line.

use crate::error::{quote, LineError, Problem};

/// The fields of one line with their names, for errors that say which field was wrong.
pub(crate) struct Fields<'a> {
    fields: Vec<&'a str>,
    names: &'a [&'a str],
}

impl<'a> Fields<'a> {
    /// Splits `line` at commas and checks that there are exactly `names.len()` fields.
    pub fn split(line: &'a str, names: &'a [&'a str]) -> Result<Self, LineError> {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(LineError::line(
                Problem::FieldCount,
                format!(
                    "expected {} comma-separated fields ({}), found {}",
                    names.len(),
                    names.join(","),
                    fields.len()
                ),
            ));
        }
        Ok(Fields { fields, names })
    }

    fn name(&self, index: usize) -> String {
        format!("{} (field {})", self.names[index], index + 1)
    }

    /// Field `index` as it stands (trimmed).
    pub fn text(&self, index: usize) -> &'a str {
        self.fields[index]
    }

    /// Field `index` as a finite number.
    pub fn number(&self, index: usize) -> Result<f64, LineError> {
        let text = self.fields[index];
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(LineError::field(
                self.name(index),
                format!("not a finite number: {}", quote(text, 24)),
            )),
        }
    }

    /// Field `index` as a raw integer code.
    pub fn integer(&self, index: usize) -> Result<i64, LineError> {
        let text = self.fields[index];
        text.parse::<i64>().map_err(|_| {
            LineError::field(
                self.name(index),
                format!("not an integer code: {}", quote(text, 24)),
            )
        })
    }

    /// An error about field `index`.
    pub fn error(&self, index: usize, message: impl Into<String>) -> LineError {
        LineError::field(self.name(index), message)
    }
}

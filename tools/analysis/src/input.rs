//! Reading the tools' CSV inputs: a header row, then one record a line. Every error names the
//! source (file), the line and the field, so a user can go straight to the bad cell.

use std::fmt;
use std::io::Read;

/// What was wrong with an input, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file (or other source) the input came from.
    pub source: String,
    /// 1-based line of the record, when the problem belongs to one line.
    pub line: Option<u64>,
    /// The column (or key) concerned, when there is one.
    pub field: Option<String>,
    pub message: String,
}

impl InputError {
    /// A problem of the input as a whole (too few positions, a singular matrix, ...).
    pub fn whole(source: &str, message: impl Into<String>) -> Self {
        Self {
            source: source.to_string(),
            line: None,
            field: None,
            message: message.into(),
        }
    }

    pub fn at(source: &str, line: u64, field: &str, message: impl Into<String>) -> Self {
        Self {
            source: source.to_string(),
            line: Some(line),
            field: Some(field.to_string()),
            message: message.into(),
        }
    }

    pub fn field(source: &str, field: &str, message: impl Into<String>) -> Self {
        Self {
            source: source.to_string(),
            line: None,
            field: Some(field.to_string()),
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": field `{field}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

/// A CSV table read record by record (never whole), with its columns found by name.
pub struct CsvTable<R: Read> {
    source: String,
    reader: csv::Reader<R>,
    headers: Vec<String>,
    record: csv::StringRecord,
}

/// One record of a [`CsvTable`], with typed access by column index.
pub struct Row<'a> {
    source: &'a str,
    line: u64,
    headers: &'a [String],
    record: &'a csv::StringRecord,
}

impl<R: Read> CsvTable<R> {
    /// Reads the header row. Surrounding spaces of names and cells are ignored.
    pub fn new(source: &str, input: R) -> Result<Self, InputError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(false)
            .comment(Some(b'#'))
            .from_reader(input);
        let headers = reader
            .headers()
            .map_err(|e| csv_error(source, &e))?
            .iter()
            .map(str::to_string)
            .collect::<Vec<_>>();
        if headers.iter().all(String::is_empty) {
            return Err(InputError::whole(
                source,
                "empty input: expected a header row",
            ));
        }
        Ok(Self {
            source: source.to_string(),
            reader,
            headers,
            record: csv::StringRecord::new(),
        })
    }

    pub fn source(&self) -> &str {
        &self.source
    }

    /// The index of a column that must be there.
    pub fn column(&self, name: &str) -> Result<usize, InputError> {
        self.optional_column(name).ok_or_else(|| {
            InputError::field(
                &self.source,
                name,
                format!(
                    "missing column (the header has: {})",
                    self.headers.join(", ")
                ),
            )
        })
    }

    pub fn optional_column(&self, name: &str) -> Option<usize> {
        self.headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
    }

    /// The next record, or None at the end of the input.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, InputError> {
        match self.reader.read_record(&mut self.record) {
            Ok(false) => Ok(None),
            Ok(true) => Ok(Some(Row {
                source: &self.source,
                line: self.record.position().map_or(0, |p| p.line()),
                headers: &self.headers,
                record: &self.record,
            })),
            Err(e) => Err(csv_error(&self.source, &e)),
        }
    }
}

impl Row<'_> {
    pub fn line(&self) -> u64 {
        self.line
    }

    /// Number of cells (the header's width: ragged rows are rejected).
    pub fn width(&self) -> usize {
        self.headers.len()
    }

    /// The cell as text (empty when the cell is empty).
    pub fn text(&self, column: usize) -> &str {
        self.record.get(column).unwrap_or("")
    }

    /// The cell as a finite number.
    pub fn number(&self, column: usize) -> Result<f64, InputError> {
        let text = self.text(column);
        match text.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            _ => Err(self.error(column, format!("expected a finite number, got `{text}`"))),
        }
    }

    /// The cell as a number, or None when it is empty.
    pub fn optional_number(&self, column: usize) -> Result<Option<f64>, InputError> {
        if self.text(column).is_empty() {
            Ok(None)
        } else {
            self.number(column).map(Some)
        }
    }

    /// An error about this row's cell in `column`.
    pub fn error(&self, column: usize, message: impl Into<String>) -> InputError {
        InputError::at(self.source, self.line, &self.headers[column], message)
    }
}

fn csv_error(source: &str, error: &csv::Error) -> InputError {
    let line = error.position().map(|p| p.line());
    let message = match error.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("expected {expected_len} fields, found {len}"),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
        _ => error.to_string(),
    };
    InputError {
        source: source.to_string(),
        line,
        field: None,
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_line_and_field() {
        let data = "position,ux\n1,2.0\n2,abc\n";
        let mut table = CsvTable::new("in.csv", data.as_bytes()).unwrap();
        let ux = table.column("ux").unwrap();
        assert_eq!(table.next_row().unwrap().unwrap().number(ux).unwrap(), 2.0);
        let row = table.next_row().unwrap().unwrap();
        let error = row.number(ux).unwrap_err();
        assert_eq!(
            error.to_string(),
            "in.csv:3: field `ux`: expected a finite number, got `abc`"
        );
        let missing = table.column("uy").unwrap_err();
        assert!(
            missing.to_string().contains("field `uy`: missing column"),
            "{missing}"
        );
    }

    #[test]
    fn ragged_rows_are_an_error_with_a_line() {
        let data = "a,b\n1,2\n3\n";
        let mut table = CsvTable::new("in.csv", data.as_bytes()).unwrap();
        table.next_row().unwrap();
        let error = table.next_row().err().unwrap();
        assert_eq!(error.line, Some(3));
    }
}

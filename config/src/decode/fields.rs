//! Typed, located access to the keys of one TOML table.
//!
//! The file is parsed into toml's spanned tree (`DeTable`) rather than straight into structs, so
//! that every error can name the full key path, its line and the text as written. A [`Section`]
//! is one table of that tree plus its key path; its getters check the TOML type and turn every
//! mismatch into a [`ConfigError`].

use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::decode::document::Document;
use crate::error::{ConfigError, MISSING};

pub(crate) type Result<T> = std::result::Result<T, ConfigError>;

/// One table of the file, e.g. the root, `process[2] (imu)` or `process[5] (fusion).complementary`.
pub(crate) struct Section<'a> {
    pub doc: Document<'a>,
    table: &'a DeTable<'a>,
    /// Span of the table's header (`[[process]]`) or inline table; `None` for the root.
    header: Option<Range<usize>>,
    /// Key path of the table, empty for the root.
    path: String,
}

/// A key present in the file.
pub(crate) struct Field<'a> {
    /// Full key path, e.g. `process[2] (imu).rate_hz`.
    pub key: String,
    /// Line of the key.
    pub line: usize,
    /// The value as written.
    pub text: String,
    pub value: &'a Spanned<DeValue<'a>>,
}

impl<'a> Field<'a> {
    /// An error about this key's value.
    pub fn error(&self, doc: &Document<'_>, message: impl Into<String>) -> ConfigError {
        doc.error(Some(self.line), &self.key, &self.text, message)
    }

    fn wrong_type(&self, doc: &Document<'_>, expected: &str) -> ConfigError {
        let found = with_article(self.value.get_ref().type_str());
        self.error(doc, format!("expected {expected}, found {found}"))
    }
}

impl<'a> Section<'a> {
    pub fn root(doc: Document<'a>, table: &'a DeTable<'a>) -> Self {
        Section {
            doc,
            table,
            header: None,
            path: String::new(),
        }
    }

    /// A table nested in this document under `path`, whose header or inline form spans `header`.
    pub fn nested(
        doc: Document<'a>,
        table: &'a DeTable<'a>,
        header: Range<usize>,
        path: String,
    ) -> Self {
        Section {
            doc,
            table,
            header: Some(header),
            path,
        }
    }

    /// Full key path of `name` in this table.
    pub fn key(&self, name: &str) -> String {
        if self.path.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.path)
        }
    }

    /// Line of the table's header; an absent key is reported there.
    pub fn line(&self) -> Option<usize> {
        self.header
            .as_ref()
            .map(|header| self.doc.line_of(header.start))
    }

    /// The key `name`, if present.
    pub fn get(&self, name: &str) -> Option<Field<'a>> {
        let (key, value) = self.table.get_key_value(name)?;
        Some(Field {
            key: self.key(name),
            line: self.doc.line_of(key.span().start),
            text: self.doc.snippet(value.span()),
            value,
        })
    }

    /// An error for the absent key `name`.
    pub fn missing(&self, name: &str, message: impl Into<String>) -> ConfigError {
        self.doc
            .error(self.line(), self.key(name), MISSING, message)
    }

    /// Fails on the first key (in file order) that is not in `allowed`.
    pub fn deny_unknown(&self, allowed: &[&str], what: &str) -> Result<()> {
        let unknown = self
            .table
            .iter()
            .filter(|(key, _)| !allowed.contains(&key.get_ref().as_ref()))
            .min_by_key(|(key, _)| key.span().start);
        match unknown {
            None => Ok(()),
            Some((key, value)) => Err(self.doc.error(
                Some(self.doc.line_of(key.span().start)),
                self.key(key.get_ref()),
                self.doc.snippet(value.span()),
                format!("unknown key in {what} (allowed: {})", allowed.join(", ")),
            )),
        }
    }

    /// A string value, if present.
    pub fn string(&self, name: &str) -> Result<Option<(Field<'a>, &'a str)>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        match field.value.get_ref() {
            DeValue::String(text) => {
                let text: &'a str = text.as_ref();
                Ok(Some((field, text)))
            }
            _ => Err(field.wrong_type(&self.doc, "a string")),
        }
    }

    /// A required string value; `why` explains the requirement when it is absent.
    pub fn required_string(&self, name: &str, why: &str) -> Result<(Field<'a>, &'a str)> {
        self.string(name)?
            .ok_or_else(|| self.missing(name, format!("required {why}")))
    }

    /// A number, if present; TOML integers are accepted too, `rate_hz = 200` is meant as 200.0.
    pub fn number(&self, name: &str) -> Result<Option<(Field<'a>, f64)>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        let number = match field.value.get_ref() {
            value @ (DeValue::Float(_) | DeValue::Integer(_)) => value_number(value),
            _ => return Err(field.wrong_type(&self.doc, "a number")),
        };
        match number {
            Some(number) => Ok(Some((field, number))),
            None => Err(field.error(&self.doc, "not a representable number")),
        }
    }

    /// A required number; `why` explains the requirement when it is absent.
    pub fn required_number(&self, name: &str, why: &str) -> Result<(Field<'a>, f64)> {
        self.number(name)?
            .ok_or_else(|| self.missing(name, format!("required {why}")))
    }

    /// An integer, if present.
    pub fn integer(&self, name: &str) -> Result<Option<(Field<'a>, i64)>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        match field.value.get_ref() {
            DeValue::Integer(integer) => {
                match i64::from_str_radix(integer.as_str(), integer.radix()) {
                    Ok(i) => Ok(Some((field, i))),
                    Err(_) => Err(field.error(&self.doc, "integer out of range")),
                }
            }
            _ => Err(field.wrong_type(&self.doc, "an integer")),
        }
    }

    /// A boolean, if present.
    pub fn boolean(&self, name: &str) -> Result<Option<(Field<'a>, bool)>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        match field.value.get_ref() {
            DeValue::Boolean(b) => {
                let b = *b;
                Ok(Some((field, b)))
            }
            _ => Err(field.wrong_type(&self.doc, "true or false")),
        }
    }

    /// An array of strings, if present.
    pub fn strings(&self, name: &str) -> Result<Option<(Field<'a>, Vec<String>)>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        let DeValue::Array(values) = field.value.get_ref() else {
            return Err(field.wrong_type(&self.doc, "an array of strings"));
        };
        let mut strings = Vec::with_capacity(values.len());
        for value in values {
            match value.get_ref() {
                DeValue::String(text) => strings.push(text.to_string()),
                other => {
                    let found = with_article(other.type_str());
                    return Err(field.error(
                        &self.doc,
                        format!("expected an array of strings, found {found} in it"),
                    ));
                }
            }
        }
        Ok(Some((field, strings)))
    }

    /// The tables of an array of tables (`[[name]]`), each as a section `name[i]`; `None` when
    /// the key is absent.
    pub fn tables(&self, name: &str) -> Result<Option<Vec<Section<'a>>>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        let DeValue::Array(entries) = field.value.get_ref() else {
            return Err(field.wrong_type(&self.doc, &format!("an array of tables ([[{name}]])")));
        };
        let mut sections = Vec::with_capacity(entries.len());
        for (index, entry) in entries.iter().enumerate() {
            let DeValue::Table(table) = entry.get_ref() else {
                let found = with_article(entry.get_ref().type_str());
                return Err(self.doc.error(
                    Some(self.doc.line_of(entry.span().start)),
                    format!("{}[{index}]", field.key),
                    self.doc.snippet(entry.span()),
                    format!("expected a table ([[{name}]]), found {found}"),
                ));
            };
            sections.push(Section::nested(
                self.doc,
                table,
                entry.span(),
                format!("{}[{index}]", field.key),
            ));
        }
        Ok(Some(sections))
    }

    /// A sub-table (`[a.b]`, dotted keys or inline), if present.
    pub fn table(&self, name: &str) -> Result<Option<Section<'a>>> {
        let Some(field) = self.get(name) else {
            return Ok(None);
        };
        match field.value.get_ref() {
            DeValue::Table(table) => Ok(Some(Section::nested(
                self.doc,
                table,
                field.value.span(),
                field.key,
            ))),
            _ => Err(field.wrong_type(&self.doc, "a table")),
        }
    }
}

/// The number a float or integer value holds; `None` for other types and unrepresentable text.
pub(crate) fn value_number(value: &DeValue<'_>) -> Option<f64> {
    match value {
        DeValue::Float(float) => float.as_str().parse::<f64>().ok(),
        DeValue::Integer(integer) => i128::from_str_radix(integer.as_str(), integer.radix())
            .ok()
            .map(|i| i as f64),
        _ => None,
    }
}

/// `"integer"` → `"an integer"`, for "expected ..., found ..." messages.
pub(crate) fn with_article(type_name: &str) -> String {
    let article = match type_name.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    };
    format!("{article} {type_name}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_root<R>(text: &str, f: impl FnOnce(Section<'_>) -> R) -> R {
        let tree = DeTable::parse(text).expect("valid TOML");
        f(Section::root(Document::new(text, "t.toml"), tree.get_ref()))
    }

    #[test]
    fn numbers_accept_integers_and_floats() {
        with_root("a = 2\nb = 2.5\nc = 0x10\nd = 'x'\ne = inf", |root| {
            assert_eq!(root.number("a").unwrap().unwrap().1, 2.0);
            assert_eq!(root.number("b").unwrap().unwrap().1, 2.5);
            assert_eq!(root.number("c").unwrap().unwrap().1, 16.0);
            assert!(root.number("e").unwrap().unwrap().1.is_infinite());
            assert!(root.number("missing").unwrap().is_none());
            let err = root.number("d").err().unwrap();
            assert_eq!(err.line, Some(4));
            assert_eq!(err.value, "'x'");
            assert_eq!(err.message, "expected a number, found a string");
        });
    }

    #[test]
    fn integers_reject_floats() {
        with_root("a = 1.5\nb = -3", |root| {
            let err = root.integer("a").err().unwrap();
            assert_eq!(err.message, "expected an integer, found a float");
            assert_eq!(root.integer("b").unwrap().unwrap().1, -3);
        });
    }

    #[test]
    fn unknown_keys_are_reported_in_file_order() {
        with_root("b = 1\nzz = 2\naa = 3\n", |root| {
            let err = root.deny_unknown(&["b"], "the top level").unwrap_err();
            assert_eq!(err.key, "zz");
            assert_eq!(err.line, Some(2));
            assert_eq!(err.value, "2");
        });
    }

    #[test]
    fn nested_keys_carry_their_path_and_header_line() {
        with_root("x = 1\n[t]\ny = 'a'\n", |root| {
            let table = root.table("t").unwrap().unwrap();
            assert_eq!(table.key("y"), "t.y");
            let err = table.missing("z", "required key");
            assert_eq!(err.key, "t.z");
            assert_eq!(err.value, MISSING);
            assert_eq!(err.line, Some(2));
            assert_eq!(root.missing("q", "m").line, None);
        });
    }
}

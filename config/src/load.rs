//! Entry points: from a path or a text to a validated [`Config`].
//!
//! Reading stops at the first problem. One precise error is more useful than a cascade of
//! follow-on errors, and the file is short enough that fixing problems one at a time is quick.

use std::path::Path;

use toml::de::{DeTable, DeValue};

use crate::decode::document::Document;
use crate::decode::fields::{with_article, Result, Section};
use crate::decode::process::{self, Decoded};
use crate::error::ConfigError;
use crate::model::Config;
use crate::validate::{
    check_estimators, check_publisher_count, check_unique_estimators, check_unique_names,
    is_valid_name, NAME_RULE,
};
use crate::{DEFAULT_TOML, EMBEDDED_ORIGIN};

const TOP_LEVEL_KEYS: &[&str] = &["prefix", "log_dir", "polling_program", "site", "process"];

/// Message when the file defines no process at all.
const NO_PROCESS: &str = "at least one [[process]] table is required";

impl Config {
    /// Reads and validates the file at `path`, or the embedded default when `path` is `None`.
    pub fn load(path: Option<&Path>) -> std::result::Result<Config, ConfigError> {
        let Some(path) = path else {
            return Config::parse(DEFAULT_TOML, EMBEDDED_ORIGIN);
        };
        let origin = path.display().to_string();
        match crate::limits::read_text(path) {
            Ok(text) => Config::parse(&text, &origin),
            Err(err) => Err(ConfigError {
                origin: origin.clone(),
                line: None,
                key: "(file)".to_string(),
                value: origin,
                message: err.to_string(),
            }),
        }
    }

    /// Parses and validates `text`; `origin` names it in errors (normally the file path).
    pub fn parse(text: &str, origin: &str) -> std::result::Result<Config, ConfigError> {
        let doc = Document::new(text, origin);
        let tree = DeTable::parse(text).map_err(|err| syntax_error(&doc, &err))?;
        let root = Section::root(doc, tree.get_ref());
        decode_root(&root)
    }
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

fn decode_root(root: &Section<'_>) -> Result<Config> {
    root.deny_unknown(TOP_LEVEL_KEYS, "the top-level table")?;
    let (field, prefix) = root.required_string("prefix", "at the top level")?;
    if !is_valid_name(prefix) {
        return Err(field.error(&root.doc, format!("prefix must be {NAME_RULE}")));
    }
    let (field, log_dir) = root.required_string("log_dir", "at the top level")?;
    if log_dir.is_empty() {
        return Err(field.error(&root.doc, "log_dir must not be empty"));
    }
    let mut decoded = decode_processes(root)?;
    check_unique_names(&root.doc, &decoded)?;
    check_unique_estimators(&root.doc, &decoded)?;
    check_estimators(&root.doc, &decoded)?;
    let polling = crate::decode::polling::decode(root, &mut decoded)?;
    let site = crate::decode::site::decode(root)?;
    // One gravity: every simulated sensor's is the site's.
    for entry in &mut decoded {
        if let crate::model::Role::Sensor(sensor) = &mut entry.process.role {
            sensor.sim.gravity_m_s2 = site.gravity_m_s2();
        }
    }
    crate::decode::bridge::check_bridges(&root.doc, &mut decoded, prefix, log_dir.as_ref())?;
    check_publisher_count(&root.doc, &decoded)?;
    Ok(Config {
        polling,
        site,
        prefix: prefix.to_string(),
        log_dir: log_dir.into(),
        processes: decoded.into_iter().map(|entry| entry.process).collect(),
        origin: root.doc.origin.to_string(),
    })
}

fn decode_processes<'a>(root: &Section<'a>) -> Result<Vec<Decoded<'a>>> {
    let Some(field) = root.get("process") else {
        return Err(root.missing("process", NO_PROCESS));
    };
    let DeValue::Array(entries) = field.value.get_ref() else {
        let found = with_article(field.value.get_ref().type_str());
        return Err(field.error(
            &root.doc,
            format!("expected an array of tables ([[process]]), found {found}"),
        ));
    };
    if entries.is_empty() {
        return Err(field.error(&root.doc, NO_PROCESS));
    }
    entries
        .iter()
        .enumerate()
        .map(|(index, entry)| process::decode(root.doc, index, entry))
        .collect()
}

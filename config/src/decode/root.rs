//! The top-level table: `prefix`, `log_dir` and the `[[process]]` array. (`polling_program` and
//! `[site]` have decoders of their own, which loading applies after the cross-process checks.)

use toml::de::DeValue;

use crate::decode::fields::{with_article, Result, Section};
use crate::decode::process::{self, Decoded};
use crate::rules::{is_valid_name, NAME_RULE};

const TOP_LEVEL_KEYS: &[&str] = &["prefix", "log_dir", "polling_program", "site", "process"];

/// Message when the file defines no process at all.
const NO_PROCESS: &str = "at least one [[process]] table is required";

/// The top-level keys as read, and every process.
pub(crate) struct TopLevel<'a> {
    pub prefix: &'a str,
    pub log_dir: &'a str,
    pub processes: Vec<Decoded<'a>>,
}

/// Reads the top level of the configuration `root`.
pub(crate) fn decode<'a>(root: &Section<'a>) -> Result<TopLevel<'a>> {
    root.deny_unknown(TOP_LEVEL_KEYS, "the top-level table")?;
    let (field, prefix) = root.required_string("prefix", "at the top level")?;
    if !is_valid_name(prefix) {
        return Err(field.error(&root.doc, format!("prefix must be {NAME_RULE}")));
    }
    let (field, log_dir) = root.required_string("log_dir", "at the top level")?;
    if log_dir.is_empty() {
        return Err(field.error(&root.doc, "log_dir must not be empty"));
    }
    let processes = decode_processes(root)?;
    Ok(TopLevel {
        prefix,
        log_dir,
        processes,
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

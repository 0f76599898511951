//! Reading a bridge process's `[process.bridge]` table into its [`BridgeSettings`] (the table's
//! keys: [`crate::bridge`]). Each value's syntax is checked here; the imports are resolved
//! once every process is known (`BridgeSettings::check`).

use crate::decode::fields::{Result, Section};
use crate::model::bridge::DEFAULT_QUEUE_SAMPLES;
use crate::model::{BridgeSettings, WireEncoding, ZenohMode};
use crate::rules::{check_endpoint, check_pattern, split_import};

/// Keys of a `[process.bridge]` table.
pub(crate) const BRIDGE_KEYS: &[&str] = &[
    "mode",
    "listen",
    "connect",
    "export",
    "import",
    "remote_config",
    "encoding",
    "zenoh_config",
    "queue_samples",
];

/// Reads `[process.bridge]` (it may be absent: then a bridge that listens on localhost and
/// moves nothing). The imports are resolved later, once every process is known
/// (`check_bridges` in `load`).
pub(crate) fn decode(section: &Section<'_>) -> Result<(BridgeSettings, Option<Located>)> {
    let mut settings = BridgeSettings {
        mode: ZenohMode::default(),
        listen: Vec::new(),
        connect: Vec::new(),
        export: Vec::new(),
        import: Vec::new(),
        remote_config: None,
        encoding: WireEncoding::default(),
        zenoh_config: None,
        queue_samples: DEFAULT_QUEUE_SAMPLES,
        imported: Vec::new(),
    };
    let Some(table) = section.table("bridge")? else {
        return Ok((settings, None));
    };
    table.deny_unknown(BRIDGE_KEYS, "a [process.bridge] table")?;
    let doc = table.doc;
    if let Some((field, name)) = table.string("mode")? {
        settings.mode = ZenohMode::from_name(name).ok_or_else(|| {
            field.error(
                &doc,
                format!("unknown mode `{name}` (expected peer or client)"),
            )
        })?;
    }
    if let Some((field, name)) = table.string("encoding")? {
        settings.encoding = WireEncoding::from_name(name).ok_or_else(|| {
            field.error(
                &doc,
                format!("unknown encoding `{name}` (expected bincode or json)"),
            )
        })?;
    }
    for (key, slot) in [
        ("listen", &mut settings.listen),
        ("connect", &mut settings.connect),
        ("export", &mut settings.export),
        ("import", &mut settings.import),
    ] {
        if let Some((field, values)) = table.strings(key)? {
            for value in &values {
                let checked = match key {
                    "listen" | "connect" => check_endpoint(value),
                    "export" => check_pattern(value),
                    _ => split_import(value).map(|_| ()),
                };
                checked.map_err(|e| field.error(&doc, e))?;
            }
            *slot = values;
        }
    }
    for (key, slot) in [
        ("remote_config", &mut settings.remote_config),
        ("zenoh_config", &mut settings.zenoh_config),
    ] {
        if let Some((field, path)) = table.string(key)? {
            if path.is_empty() {
                return Err(field.error(&doc, "must name a file"));
            }
            *slot = Some(doc.resolve(path));
        }
    }
    if let Some((field, n)) = table.integer("queue_samples")? {
        if !(1..=1_000_000).contains(&n) {
            return Err(field.error(&doc, "must be 1 to 1000000 samples"));
        }
        settings.queue_samples = n as usize;
    }
    let located = Located {
        line: table.get("import").map(|f| f.line).or(table.line()),
        key: table.key("import"),
        remote_key: table.key("remote_config"),
    };
    Ok((settings, Some(located)))
}

/// Where a bridge table is, for the errors of the checks that need every process.
pub(crate) struct Located {
    pub line: Option<usize>,
    pub key: String,
    pub remote_key: String,
}

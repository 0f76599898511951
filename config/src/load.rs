//! Entry points: from a path or a text to a validated [`Config`].
//!
//! Reading stops at the first problem. One precise error is more useful than a cascade of
//! follow-on errors, and the file is short enough that fixing problems one at a time is quick.
//!
//! Loading is the top layer of the crate: `decode` builds the configuration's types from the
//! tables, `validate` checks them across fields, and this module runs the two in the order
//! below, so that the first problem of the file is the one reported.

use std::path::Path;

use toml::de::DeTable;

use crate::decode::document::{syntax_error, Document};
use crate::decode::fields::{Result, Section};
use crate::decode::process::Decoded;
use crate::error::ConfigError;
use crate::model::{Config, Role, Site};
use crate::validate::{
    check_estimators, check_publisher_count, check_unique_estimators, check_unique_names,
};
use crate::{DEFAULT_TOML, EMBEDDED_ORIGIN};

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

fn decode_root(root: &Section<'_>) -> Result<Config> {
    let top = crate::decode::root::decode(root)?;
    let (prefix, log_dir, mut decoded) = (top.prefix, top.log_dir, top.processes);
    check_unique_names(&root.doc, &decoded)?;
    check_unique_estimators(&root.doc, &decoded)?;
    check_estimators(&root.doc, &decoded)?;
    let polling = crate::decode::polling::decode(root, &mut decoded)?;
    let site = crate::decode::site::decode(root)?;
    // One gravity: every simulated sensor's is the site's.
    for entry in &mut decoded {
        if let Role::Sensor(sensor) = &mut entry.process.role {
            sensor.sim.gravity_m_s2 = site.gravity_m_s2();
        }
    }
    check_bridges(&root.doc, &mut decoded, prefix, log_dir.as_ref())?;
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

/// Resolves every bridge's imports and checks its exports against the whole configuration.
///
/// Here rather than in `validate` because it loads another file, the remote pipeline's
/// configuration (with [`Config::load`]): the checks themselves are `BridgeSettings::check`.
fn check_bridges(
    doc: &Document<'_>,
    decoded: &mut [Decoded<'_>],
    prefix: &str,
    log_dir: &std::path::Path,
) -> Result<()> {
    // The local channels, as a configuration of the processes read so far.
    let local = Config {
        prefix: prefix.to_string(),
        log_dir: log_dir.to_path_buf(),
        processes: decoded.iter().map(|d| d.process.clone()).collect(),
        polling: None,
        site: Site::default(),
        origin: doc.origin.to_string(),
    };
    for entry in decoded.iter_mut() {
        let Role::Bridge(bridge) = &mut entry.process.role else {
            continue;
        };
        let located = entry.bridge.as_ref();
        let line = located.and_then(|l| l.line);
        let remote = if bridge.import.is_empty() {
            None
        } else {
            Some(Config::load(bridge.remote_config.as_deref()).map_err(|e| {
                doc.error(
                    line,
                    located.map_or("remote_config".to_string(), |l| l.remote_key.clone()),
                    bridge
                        .remote_config
                        .as_ref()
                        .map_or("(embedded default)".to_string(), |p| {
                            p.display().to_string()
                        }),
                    format!("cannot load the remote pipeline's configuration: {e}"),
                )
            })?)
        };
        let remote = remote.as_ref().unwrap_or(&local);
        bridge.check(&local, remote).map_err(|e| {
            doc.error(
                line,
                located.map_or("bridge".to_string(), |l| l.key.clone()),
                bridge.import.join(", "),
                e,
            )
        })?;
    }
    Ok(())
}

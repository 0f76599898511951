//! A bridge process (`kind = "bridge"`, table `[process.bridge]`): which channels it exports
//! over Zenoh, which of another pipeline's it imports, and how it reaches its peers.
//!
//! ```toml
//! [[process]]
//! name = "bridge"
//! kind = "bridge"
//! [process.bridge]
//! mode = "peer"                              # or "client" (through a Zenoh router)
//! listen = ["tcp/127.0.0.1:7447"]            # the default when neither listen nor connect is given
//! connect = []                               # e.g. ["tcp/robot.local:7447"]
//! export = ["fused/**", "health/*"]          # {channel}/{owner} of this pipeline
//! import = ["robot/fused/**"]                # {remote prefix}/{channel}/{owner}
//! remote_config = "robot.toml"               # the remote pipeline's configuration (default: the embedded one)
//! encoding = "bincode"                       # or "json" (the MCAP log's JSON), for foreign clients
//! zenoh_config = "zenoh.json5"               # a Zenoh configuration file: TLS, access control
//! queue_samples = 1024                       # bounded queue each way; a full one drops (counted)
//! ```
//!
//! The imported channels are resolved here, against the remote pipeline's configuration: the
//! importing side's logger and health monitor then know every one of them, with its nominal
//! rate, as if its own processes published it ([`crate::model::channels::published_channels`]).

use std::path::PathBuf;

use serde::Serialize;
use shm_types::Channel;

use crate::decode::fields::{Result, Section};
use crate::model::channels::{own_channels, PublishedChannel};
use crate::model::Config;
use crate::validate::is_valid_name;

/// Where the bridge listens when the file names neither `listen` nor `connect`: this host only,
/// on Zenoh's usual port.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Samples each of the bridge's queues (export to the network, network to import) holds before
/// it drops the newest, when the file does not say.
pub const DEFAULT_QUEUE_SAMPLES: usize = 1024;

/// The link protocols this build of the bridge has (Zenoh's other links are not compiled in).
pub const ENDPOINT_PROTOCOLS: [&str; 2] = ["tcp", "tls"];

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

/// Settings of a bridge process.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeSettings {
    pub mode: ZenohMode,
    /// Endpoints to listen on, as written (see [`BridgeSettings::listen_endpoints`]).
    pub listen: Vec<String>,
    /// Endpoints of peers (or, in client mode, routers) to connect to.
    pub connect: Vec<String>,
    /// `{channel}/{owner}` patterns of this pipeline's own channels to publish on Zenoh.
    pub export: Vec<String>,
    /// `{remote prefix}/{channel}/{owner}` patterns to take from Zenoh and republish here.
    pub import: Vec<String>,
    /// The remote pipeline's configuration the imports were resolved against (`None`: the
    /// embedded default).
    pub remote_config: Option<PathBuf>,
    /// How exported samples are encoded.
    pub encoding: WireEncoding,
    /// A Zenoh configuration file the bridge starts from (TLS certificates, access control,
    /// timeouts); `mode`, `listen` and `connect` override it.
    pub zenoh_config: Option<PathBuf>,
    /// Bound of each of the bridge's queues, samples.
    pub queue_samples: usize,
    /// What `import` resolved to: every remote channel it matched.
    pub imported: Vec<ImportedChannel>,
}

impl BridgeSettings {
    /// The endpoints to listen on: as configured, or [`DEFAULT_LISTEN`] when neither `listen`
    /// nor `connect` is configured (a bridge that only connects listens nowhere).
    pub fn listen_endpoints(&self) -> Vec<String> {
        if self.listen.is_empty() && self.connect.is_empty() {
            vec![DEFAULT_LISTEN.to_string()]
        } else {
            self.listen.clone()
        }
    }

    /// The channels of `config` that [`BridgeSettings::export`] names.
    pub fn exported(&self, config: &Config) -> Vec<PublishedChannel> {
        own_channels(config)
            .into_iter()
            .filter(|c| self.export.iter().any(|p| pattern_matches(p, &c.path())))
            .collect()
    }

    /// Checks every value and resolves the imports against `remote` (the remote pipeline's
    /// configuration) and this pipeline's own channels `local`. The error says what is wrong
    /// with which value; the configuration file and the command line both go through here.
    pub fn check(&mut self, local: &Config, remote: &Config) -> std::result::Result<(), String> {
        for endpoint in self.listen.iter().chain(&self.connect) {
            check_endpoint(endpoint)?;
        }
        if self.queue_samples == 0 {
            return Err("queue_samples must be at least 1".to_string());
        }
        let local_channels = own_channels(local);
        for pattern in &self.export {
            check_pattern(pattern)?;
            if !local_channels
                .iter()
                .any(|c| pattern_matches(pattern, &c.path()))
            {
                return Err(format!(
                    "export `{pattern}` matches none of this pipeline's channels ({})",
                    paths(&local_channels)
                ));
            }
        }
        let remote_channels = own_channels(remote);
        let mut imported: Vec<ImportedChannel> = Vec::new();
        for pattern in &self.import {
            let (prefix, rest) = split_import(pattern)?;
            let matched: Vec<_> = remote_channels
                .iter()
                .filter(|c| pattern_matches(rest, &c.path()))
                .collect();
            if matched.is_empty() {
                return Err(format!(
                    "import `{pattern}` matches none of the remote pipeline's channels ({}; \
                     remote_config names its configuration)",
                    paths(&remote_channels)
                ));
            }
            for c in matched {
                if let Some(local) = local_channels.iter().find(|l| l.path() == c.path()) {
                    return Err(format!(
                        "import `{pattern}` brings `{}`, which this pipeline's process `{}` \
                         publishes itself: rename one of them",
                        c.path(),
                        local.process
                    ));
                }
                if let Some(other) = imported.iter().find(|i| i.path() == c.path()) {
                    if other.remote_prefix != prefix {
                        return Err(format!(
                            "import `{pattern}` brings `{}`, which is imported from `{}` too",
                            c.path(),
                            other.remote_prefix
                        ));
                    }
                    continue;
                }
                imported.push(ImportedChannel {
                    remote_prefix: prefix.to_string(),
                    channel: c.channel,
                    owner: c.owner.clone(),
                    rate_hz: c.rate_hz,
                });
            }
        }
        self.imported = imported;
        Ok(())
    }
}

/// One remote channel a bridge imports.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedChannel {
    pub remote_prefix: String,
    pub channel: Channel,
    pub owner: String,
    /// Its nominal rate in the remote pipeline, Hz.
    pub rate_hz: f64,
}

impl ImportedChannel {
    /// `{channel}/{owner}`.
    pub fn path(&self) -> String {
        format!("{}/{}", self.channel.name(), self.owner)
    }
}

/// Zenoh's session mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Talks to its peers directly (two bridges, or a bridge and a Zenoh client).
    #[default]
    Peer,
    /// Talks only through a Zenoh router it connects to.
    Client,
}

impl ZenohMode {
    pub fn name(&self) -> &'static str {
        match self {
            ZenohMode::Peer => "peer",
            ZenohMode::Client => "client",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [ZenohMode::Peer, ZenohMode::Client]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// How samples travel on Zenoh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WireEncoding {
    /// bincode 2 (standard configuration) of the payload's serde form: compact, for shmfusion
    /// peers.
    #[default]
    Bincode,
    /// The JSON the MCAP log holds, for foreign clients.
    Json,
}

impl WireEncoding {
    pub fn name(&self) -> &'static str {
        match self {
            WireEncoding::Bincode => "bincode",
            WireEncoding::Json => "json",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [WireEncoding::Bincode, WireEncoding::Json]
            .into_iter()
            .find(|e| e.name() == name)
    }
}

/// Whether `path` (`a/b/c`) matches `pattern`: segments are names, `*` (any one segment) or
/// `**` (any number of segments, none included), as in Zenoh's key expressions.
pub fn pattern_matches(pattern: &str, path: &str) -> bool {
    let pattern: Vec<&str> = pattern.split('/').collect();
    let path: Vec<&str> = path.split('/').collect();
    matches_segments(&pattern, &path)
}

fn matches_segments(pattern: &[&str], path: &[&str]) -> bool {
    match (pattern.first(), path.first()) {
        (None, None) => true,
        (Some(&"**"), _) => {
            matches_segments(&pattern[1..], path)
                || (!path.is_empty() && matches_segments(pattern, &path[1..]))
        }
        (Some(&p), Some(&s)) => (p == "*" || p == s) && matches_segments(&pattern[1..], &path[1..]),
        _ => false,
    }
}

/// Checks a `{channel}/{owner}` pattern's syntax: each segment a name, `*` or `**`, and a
/// first segment that is a name a channel's.
fn check_pattern(pattern: &str) -> std::result::Result<(), String> {
    for (i, segment) in pattern.split('/').enumerate() {
        if segment == "*" || segment == "**" {
            continue;
        }
        if !is_valid_name(segment) {
            return Err(format!(
                "`{pattern}`: segment `{segment}` must be a name (A-Z, a-z, 0-9, '_', '-'), `*` or `**`"
            ));
        }
        if i == 0 && Channel::from_name(segment).is_none() {
            return Err(format!(
                "`{pattern}`: `{segment}` is no channel (expected one of {})",
                channel_names()
            ));
        }
    }
    Ok(())
}

/// Splits an import pattern into its remote prefix and its `{channel}/{owner}` pattern.
fn split_import(pattern: &str) -> std::result::Result<(&str, &str), String> {
    let Some((prefix, rest)) = pattern.split_once('/') else {
        return Err(format!(
            "import `{pattern}` must be {{remote prefix}}/{{channel}}/{{owner}}, e.g. robot/fused/**"
        ));
    };
    if !is_valid_name(prefix) {
        return Err(format!(
            "import `{pattern}`: the remote prefix `{prefix}` must be a name (A-Z, a-z, 0-9, '_', '-')"
        ));
    }
    check_pattern(rest)?;
    Ok((prefix, rest))
}

/// Checks that `endpoint` is `protocol/address` with a protocol this build has.
pub fn check_endpoint(endpoint: &str) -> std::result::Result<(), String> {
    match endpoint.split_once('/') {
        Some((protocol, address))
            if ENDPOINT_PROTOCOLS.contains(&protocol) && !address.is_empty() =>
        {
            Ok(())
        }
        _ => Err(format!(
            "endpoint `{endpoint}` must be {}/HOST:PORT (the links this build has)",
            ENDPOINT_PROTOCOLS.join("/HOST:PORT or ")
        )),
    }
}

fn paths(channels: &[PublishedChannel]) -> String {
    let all: Vec<String> = channels.iter().map(PublishedChannel::path).collect();
    all.join(", ")
}

fn channel_names() -> String {
    let names: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
    names.join(", ")
}

/// Reads `[process.bridge]` (it may be absent: then a bridge that listens on localhost and
/// moves nothing). The imports are resolved later, once every process is known
/// ([`check_bridges`]).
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

/// Resolves every bridge's imports and checks its exports against the whole configuration.
pub(crate) fn check_bridges(
    doc: &crate::decode::document::Document<'_>,
    decoded: &mut [crate::decode::process::Decoded<'_>],
    prefix: &str,
    log_dir: &std::path::Path,
) -> Result<()> {
    // The local channels, as a configuration of the processes read so far.
    let local = Config {
        prefix: prefix.to_string(),
        log_dir: log_dir.to_path_buf(),
        processes: decoded.iter().map(|d| d.process.clone()).collect(),
        polling: None,
        site: crate::decode::site::Site::default(),
        origin: doc.origin.to_string(),
    };
    for entry in decoded.iter_mut() {
        let crate::model::Role::Bridge(bridge) = &mut entry.process.role else {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_like_zenoh_key_expressions() {
        assert!(pattern_matches("fused/**", "fused/complementary"));
        assert!(pattern_matches("health/*", "health/health"));
        assert!(pattern_matches("imu/imu", "imu/imu"));
        assert!(!pattern_matches("imu/imu", "imu/imu2"));
        assert!(!pattern_matches("fused/*", "imu/imu"));
        assert!(pattern_matches("**", "imu/imu"));
        assert!(pattern_matches("*/imu", "truth/imu"));
        assert!(!pattern_matches("*", "imu/imu"));
    }

    #[test]
    fn bad_patterns_and_endpoints_are_named() {
        assert!(check_pattern("fused/**").is_ok());
        assert!(check_pattern("**").is_ok());
        assert!(check_pattern("nonsense/*")
            .unwrap_err()
            .contains("no channel"));
        assert!(check_pattern("fused/a.b").is_err());
        assert!(split_import("fused").is_err());
        assert_eq!(
            split_import("robot/fused/**").unwrap(),
            ("robot", "fused/**")
        );
        assert!(split_import("ro bot/fused/**").is_err());
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("udp/127.0.0.1:7447").is_err());
        assert!(check_endpoint("127.0.0.1:7447").is_err());
    }

    fn settings(export: &[&str], import: &[&str]) -> BridgeSettings {
        BridgeSettings {
            mode: ZenohMode::Peer,
            listen: vec![],
            connect: vec![],
            export: export.iter().map(|s| s.to_string()).collect(),
            import: import.iter().map(|s| s.to_string()).collect(),
            remote_config: None,
            encoding: WireEncoding::Bincode,
            zenoh_config: None,
            queue_samples: 8,
            imported: vec![],
        }
    }

    #[test]
    fn imports_resolve_against_the_remote_pipeline() {
        let remote = Config::load(None).unwrap();
        // A station with no publisher of its own.
        let local = Config::parse(
            "prefix = \"station\"\nlog_dir = \"l\"\n[[process]]\nname = \"logger\"\nkind = \"logger\"\n",
            "station.toml",
        )
        .unwrap();
        let mut s = settings(&[], &["robot/fused/**", "robot/health/*"]);
        s.check(&local, &remote).unwrap();
        let paths: Vec<_> = s.imported.iter().map(ImportedChannel::path).collect();
        // Five estimators' states and the health report.
        assert_eq!(paths.len(), 6, "{paths:?}");
        assert!(paths.contains(&"health/health".to_string()));
        assert!(s.imported.iter().all(|i| i.remote_prefix == "robot"));
        let complementary = s.imported.iter().find(|i| i.owner == "complementary");
        assert_eq!(complementary.unwrap().rate_hz, 200.0);
        // The default pipeline publishes what it would import: refused.
        let mut clash = settings(&[], &["robot/health/*"]);
        assert!(clash
            .check(&remote, &remote)
            .unwrap_err()
            .contains("publishes itself"));
        let mut none = settings(&[], &["robot/gnss/nosuch"]);
        assert!(none
            .check(&local, &remote)
            .unwrap_err()
            .contains("matches none"));
        let mut export = settings(&["climate/*"], &[]);
        assert!(export.check(&local, &remote).is_err());
        assert!(export.check(&remote, &remote).is_ok());
        assert_eq!(export.exported(&remote).len(), 1);
    }

    #[test]
    fn the_default_listens_on_localhost_only() {
        let mut s = settings(&[], &[]);
        assert_eq!(s.listen_endpoints(), vec![DEFAULT_LISTEN.to_string()]);
        s.connect = vec!["tcp/127.0.0.1:1".to_string()];
        assert!(s.listen_endpoints().is_empty());
    }
}

//! A bridge process's settings: which channels it exports over Zenoh, which of another
//! pipeline's it imports, how it reaches its peers (the table: [`crate::bridge`]).

use std::path::PathBuf;

use serde::Serialize;
use shm_types::Channel;

/// Where the bridge listens when the file names neither `listen` nor `connect`: this host only,
/// on Zenoh's usual port.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Samples each of the bridge's queues (export to the network, network to import) holds before
/// it drops the newest, when the file does not say.
pub const DEFAULT_QUEUE_SAMPLES: usize = 1024;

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

#[cfg(test)]
pub(crate) mod tests {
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

    /// A bridge exporting `export` and importing `import`, with nothing resolved yet.
    pub(crate) fn settings(export: &[&str], import: &[&str]) -> BridgeSettings {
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
    fn the_default_listens_on_localhost_only() {
        let mut s = settings(&[], &[]);
        assert_eq!(s.listen_endpoints(), vec![DEFAULT_LISTEN.to_string()]);
        s.connect = vec!["tcp/127.0.0.1:1".to_string()];
        assert!(s.listen_endpoints().is_empty());
    }
}

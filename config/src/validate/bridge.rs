//! A bridge's values checked and its imports resolved against the remote pipeline: what the
//! configuration file and `shmfusion bridge`'s command line both go through.

use crate::model::bridge::pattern_matches;
use crate::model::channels::{own_channels, PublishedChannel};
use crate::model::{BridgeSettings, Config, ImportedChannel};
use crate::rules::{check_endpoint, check_pattern, split_import};

impl BridgeSettings {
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

fn paths(channels: &[PublishedChannel]) -> String {
    let all: Vec<String> = channels.iter().map(PublishedChannel::path).collect();
    all.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bridge::tests::settings;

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
}

//! A running `shmfusion up` for the fault tests: started with its own prefix and log
//! directory, waited for until every process has joined the bus, hit with `shmfusion chaos`,
//! and read back (MCAP log, run summary, health reports, fused states) when it has stopped.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use shm_types::{HealthReport, HealthState};
use shmfusion_runtime::bus::{alive_nodes, iceoryx_config};
use shmfusion_runtime::{Bus, Subscriber};

use crate::{leftovers, read_log, run, unique_prefix, Log, Logged, Started};

/// The processes the configuration at `config` (the default when `None`) starts, in file order;
/// the live view only when `foxglove` (the tests start `up` with `--foxglove off` otherwise).
pub fn processes_of(config: Option<&Path>, foxglove: bool) -> Vec<String> {
    let config = shmfusion_config::Config::load(config).expect("the test's configuration loads");
    config
        .processes
        .iter()
        .filter(|p| foxglove || !matches!(p.role, shmfusion_config::Role::Foxglove(_)))
        .map(|p| p.name.clone())
        .collect()
}

pub struct Pipeline {
    pub prefix: String,
    /// The health monitor's process name (its reports are `health/{health}`).
    pub health: String,
    /// The log directory's parent (taken by [`Pipeline::finish`]).
    dir: Option<tempfile::TempDir>,
    up: Started,
}

/// What a stopped pipeline left.
pub struct Finished {
    pub output: Output,
    pub stderr: String,
    pub mcap: PathBuf,
    pub summary: serde_json::Value,
    /// Holds the log directory until the test is done with it.
    pub dir: tempfile::TempDir,
}

impl Pipeline {
    /// Starts the default pipeline and waits until all its processes are on the bus and
    /// publishing. It runs until [`Pipeline::finish`] (or at most a minute, should the test
    /// get stuck).
    pub fn start(tag: &str) -> Self {
        Self::start_config(tag, None)
    }

    /// [`Pipeline::start`] of the configuration at `config` (the default when `None`; it must
    /// have a health monitor), waiting for every process it lists.
    pub fn start_config(tag: &str, config: Option<&Path>) -> Self {
        Self::start_full(tag, config, "health", &[])
    }

    /// [`Pipeline::start_config`] with `extra` arguments for `up`.
    pub fn start_with(tag: &str, config: Option<&Path>, extra: &[&str]) -> Self {
        Self::start_full(tag, config, "health", extra)
    }

    /// [`Pipeline::start_config`] with a health monitor of another name than `health`.
    pub fn start_watched(tag: &str, config: Option<&Path>, health: &str) -> Self {
        Self::start_full(tag, config, health, &[])
    }

    /// The general form: the health monitor's name and `extra` arguments for `up`.
    pub fn start_full(tag: &str, config: Option<&Path>, health: &str, extra: &[&str]) -> Self {
        let duration_s = 60.0;
        let prefix = unique_prefix(tag);
        let dir = tempfile::tempdir().unwrap();
        let log_dir = dir.path().join("logs");
        let duration = duration_s.to_string();
        let mut args = vec![
            "up",
            "--duration",
            &duration,
            "--prefix",
            &prefix,
            "--log-dir",
            log_dir.to_str().unwrap(),
        ];
        if let Some(config) = config {
            args.extend(["--config", config.to_str().unwrap()]);
        }
        // Without the live view unless asked for: its port is one per machine, and the other
        // tests do not look.
        let foxglove = extra.contains(&"--foxglove");
        if !foxglove {
            args.extend(["--foxglove", "off"]);
        }
        args.extend_from_slice(extra);
        let up = Started::spawn("shmfusion", &args);
        let pipeline = Self {
            prefix,
            health: health.to_string(),
            dir: Some(dir),
            up,
        };
        let processes = processes_of(config, foxglove);
        let processes: Vec<&str> = processes.iter().map(String::as_str).collect();
        pipeline.wait_for_nodes(&processes, Duration::from_secs(30));
        pipeline.wait_until_healthy(Duration::from_secs(30));
        pipeline
    }

    /// Waits until a health report says every publisher is OK: every process has not only
    /// joined the bus but is publishing (the fusion daemon has subscribed to every sensor).
    pub fn wait_until_healthy(&self, timeout: Duration) {
        let bus = Bus::open(&self.prefix, "test-probe").unwrap();
        let reports = Subscriber::<HealthReport>::create(&bus, &self.health).unwrap();
        let deadline = Instant::now() + timeout;
        let mut last = None;
        loop {
            if let Some(report) = reports.latest().unwrap() {
                let entries = &report.entries[..report.count as usize];
                if !entries.is_empty() && entries.iter().all(|e| e.state == HealthState::Ok as u32)
                {
                    break;
                }
                last = Some(report);
            }
            assert!(
                Instant::now() < deadline,
                "the pipeline never became healthy: {last:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        drop(reports);
        bus.close();
    }

    /// Waits until every one of `names` has a live node.
    pub fn wait_for_nodes(&self, names: &[&str], timeout: Duration) {
        let config = iceoryx_config(&self.prefix).unwrap();
        let deadline = Instant::now() + timeout;
        loop {
            let alive = alive_nodes(&config).unwrap_or_default();
            if names.iter().all(|n| alive.iter().any(|a| a == n)) {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "not all of {names:?} joined the bus (alive: {alive:?})"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Runs `shmfusion chaos ARGS --prefix PREFIX` and returns the JSON line it printed.
    pub fn chaos(&self, args: &[&str]) -> serde_json::Value {
        let mut all = vec!["chaos"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--prefix", &self.prefix]);
        let out = run("shmfusion", &all);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "chaos {args:?} failed: {}\n{stdout}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_str(stdout.trim())
            .unwrap_or_else(|e| panic!("chaos printed no JSON ({e}): {stdout}"))
    }

    /// `up`'s state file.
    fn state(&self) -> serde_json::Value {
        let dir = shmfusion_runtime::bus::state_dir();
        let text = std::fs::read_to_string(dir.join(format!("{}.json", self.prefix))).unwrap();
        serde_json::from_str(&text).unwrap()
    }

    /// The MCAP file `up` told its logger to write, from `up`'s state file.
    pub fn mcap(&self) -> PathBuf {
        PathBuf::from(self.state()["mcap"].as_str().unwrap())
    }

    /// The epoch `up` gave every process (`CLOCK_MONOTONIC` ns), from its state file.
    pub fn epoch_ns(&self) -> u64 {
        self.state()["epoch_ns"].as_u64().unwrap()
    }

    /// The pid of process `name`: the child of this pipeline's `up` running its program.
    pub fn pid_of(&self, name: &str) -> u32 {
        self.find_pid_of(name)
            .unwrap_or_else(|| panic!("no `{name}` child of up"))
    }

    /// [`Pipeline::pid_of`], `None` while `up` has no such child (between a kill and the
    /// restart).
    pub fn find_pid_of(&self, name: &str) -> Option<u32> {
        let up = self.up.0.as_ref().unwrap().id();
        // /proc keeps 15 characters of a command name.
        let mut comm = format!("shmfusion-{name}");
        comm.truncate(15);
        crate::children_named(up, &comm).first().copied()
    }

    /// Waits for `up` to end by itself (it gave up, or its --duration is over), and returns
    /// its output and the log directory.
    pub fn wait_exit(mut self) -> (Output, tempfile::TempDir) {
        let output = Started(self.up.0.take()).wait();
        (output, self.dir.take().expect("finished once"))
    }

    /// Lets the pipeline run for `settle` more, stops it as Ctrl-C would (SIGTERM to `up`),
    /// checks that it left no shared memory, and reads the summary. (Stopping it from here
    /// rather than with `--duration` keeps the scenario's timing independent of how long the
    /// start took on a loaded machine.)
    pub fn finish(mut self, settle: Duration) -> Finished {
        std::thread::sleep(settle);
        let output = Started(self.up.0.take()).stop();
        let stderr = String::from_utf8_lossy(&output.stderr).to_string();
        let stdout = String::from_utf8_lossy(&output.stdout);
        let mcap = PathBuf::from(
            stdout
                .lines()
                .find(|l| l.ends_with(".mcap"))
                .unwrap_or_else(|| panic!("no MCAP path printed:\n{stdout}\n{stderr}")),
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(mcap.with_extension("summary.json")).unwrap(),
        )
        .unwrap();
        assert!(
            leftovers(&self.prefix).is_empty(),
            "left behind: {:?}",
            leftovers(&self.prefix)
        );
        Finished {
            output,
            stderr,
            mcap,
            summary,
            dir: self.dir.take().expect("finished once"),
        }
    }
}

impl Drop for Pipeline {
    /// A test that fails midway still stops its pipeline the clean way (SIGTERM to `up`, which
    /// stops its children in order and removes their shared memory), not with SIGKILL.
    fn drop(&mut self) {
        let Some(mut child) = self.up.0.take() else {
            return;
        };
        // SAFETY: kill on our own child's pid.
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
        let deadline = Instant::now() + Duration::from_secs(15);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}

impl Finished {
    pub fn log(&self) -> Log {
        read_log(&self.mcap).unwrap()
    }

    /// The summary entry of process `name`.
    pub fn process(&self, name: &str) -> &serde_json::Value {
        self.summary["processes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap_or_else(|| panic!("{name} not in {}", self.summary))
    }

    /// Restarts of every process, by name.
    pub fn restarts(&self) -> Vec<(String, u64)> {
        self.summary["processes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                (
                    p["name"].as_str().unwrap().to_string(),
                    p["restarts"].as_u64().unwrap(),
                )
            })
            .collect()
    }

    /// Asserts that `up` restarted process `killed` once and nothing else.
    pub fn assert_only_restarted(&self, killed: &str) {
        for (name, restarts) in self.restarts() {
            assert_eq!(
                restarts,
                u64::from(name == killed),
                "{name}: {}",
                self.summary
            );
        }
    }
}

/// One health entry of one published report.
#[derive(Debug, Clone)]
pub struct HealthSeen {
    /// When the report was published (`CLOCK_MONOTONIC` ns).
    pub published_ns: u64,
    pub transition_report: bool,
    pub state: u32,
    pub changed_ns: u64,
    pub entry: serde_json::Value,
}

/// Every report's entry for `publisher` (a topic like `/imu/imu`), in order.
pub fn health_of(log: &Log, publisher: &str) -> Vec<HealthSeen> {
    health_by(log, "/health/health", publisher)
}

/// [`health_of`] as the health monitor of topic `monitor` judged it.
pub fn health_by(log: &Log, monitor: &str, publisher: &str) -> Vec<HealthSeen> {
    log.topics[monitor]
        .iter()
        .filter_map(|m| {
            let entries = m.json["entries"].as_array()?;
            let entry = entries.iter().find(|e| e["publisher"] == publisher)?;
            let state = HealthState::ALL
                .into_iter()
                .find(|s| entry["state"] == s.name())?;
            Some(HealthSeen {
                published_ns: m.publish_time,
                transition_report: m.json["trigger"] == "transition",
                state: state as u32,
                // null: never changed.
                changed_ns: entry["changed_ns"].as_u64().unwrap_or(0),
                entry: entry.clone(),
            })
        })
        .collect()
}

/// The first report after `after_ns` that shows `publisher` in `state`.
pub fn first_in_state(
    log: &Log,
    publisher: &str,
    state: HealthState,
    after_ns: u64,
) -> Option<HealthSeen> {
    health_of(log, publisher)
        .into_iter()
        .find(|h| h.state == state as u32 && h.published_ns >= after_ns)
}

/// The longest interval between consecutive messages of `messages` (by log time), ns, and
/// where it ended.
pub fn longest_gap(messages: &[Logged]) -> (u64, u64) {
    messages
        .windows(2)
        .map(|w| (w[1].log_time.saturating_sub(w[0].log_time), w[1].log_time))
        .max()
        .unwrap_or((0, 0))
}

/// Fields of a record whose `null` means "none" (not estimated, not yet), not a NaN.
const NULL_MEANS_NONE: [&str; 4] = [
    "covariance_diagonal",
    "imu_sample_ns",
    "changed_ns",
    "last_seen_age_ms",
];

/// Whether every number in `value` is a finite JSON number (NaN and infinities are logged as
/// null), leaving out the fields where null means none.
pub fn all_finite(value: &serde_json::Value) -> bool {
    match value {
        serde_json::Value::Null => false,
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(o) => o
            .iter()
            .filter(|(k, _)| !NULL_MEANS_NONE.contains(&k.as_str()))
            .all(|(_, v)| all_finite(v)),
        _ => true,
    }
}

/// Messages of an MCAP file read with the mcap crate's streaming reader up to the first damaged
/// record (a file whose writer was killed has no summary and may end inside a chunk). Returns
/// the messages by topic and the error that ended the reading, if any.
pub fn read_until_damage(
    path: &Path,
) -> (
    std::collections::BTreeMap<String, Vec<Logged>>,
    Option<String>,
) {
    let bytes = std::fs::read(path).unwrap();
    let mut topics: std::collections::BTreeMap<String, Vec<Logged>> = Default::default();
    let stream = match mcap::MessageStream::new(&bytes) {
        Ok(s) => s,
        Err(e) => return (topics, Some(e.to_string())),
    };
    for message in stream {
        match message {
            Ok(m) => {
                let json: serde_json::Value = if m.channel.message_encoding == "json" {
                    serde_json::from_slice(&m.data).unwrap_or(serde_json::Value::Null)
                } else {
                    serde_json::Value::Null
                };
                let header = |key: &str| json["header"][key].as_u64();
                topics
                    .entry(m.channel.topic.clone())
                    .or_default()
                    .push(Logged {
                        sequence: m.sequence,
                        log_time: header("sample_ns").unwrap_or(m.log_time),
                        publish_time: header("publish_ns").unwrap_or(m.publish_time),
                        unix_log_time: m.log_time,
                        json,
                    })
            }
            Err(e) => return (topics, Some(e.to_string())),
        }
    }
    (topics, None)
}

/// The log files of a run, oldest first: `{stem}.mcap`, then `{stem}.1.mcap`, ...
pub fn log_files(done: &Finished) -> Vec<PathBuf> {
    // As `up` reports them in its summary (a restarted logger writes `{stem}.{n}.mcap`).
    done.summary["mcap_files"]
        .as_array()
        .unwrap_or_else(|| panic!("no mcap_files in {}", done.summary))
        .iter()
        .map(|p| PathBuf::from(p.as_str().unwrap()))
        .collect()
}

/// The `mcap` Python package's view of a damaged file, or `None` when it is not installed
/// (outside CI; CI must have it).
pub fn python_salvage(path: &Path) -> Option<serde_json::Value> {
    if !crate::python::has_module("mcap") {
        return None;
    }
    let script = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/mcap_salvage.py"
    ));
    let stdout = crate::python::run_script(script, &[path]);
    Some(serde_json::from_slice(&stdout).unwrap())
}

/// Reads a damaged file both ways; returns the message count and the newest log time.
pub fn salvage(path: &Path) -> (usize, u64) {
    let (topics, stopped_by) = read_until_damage(path);
    let count: usize = topics.values().map(Vec::len).sum();
    let newest_of = |time: fn(&Logged) -> u64| {
        topics
            .values()
            .flat_map(|m| m.iter().filter(|m| !m.json.is_null()).map(time))
            .max()
            .unwrap_or(0)
    };
    let newest = newest_of(|m| m.log_time);
    let newest_unix = topics
        .values()
        .flat_map(|m| m.iter().map(|m| m.unix_log_time))
        .max()
        .unwrap_or(0);
    eprintln!(
        "{}: {count} messages salvaged, stopped by {stopped_by:?}",
        path.display()
    );
    if let Some(python) = python_salvage(path) {
        for (topic, messages) in &topics {
            assert_eq!(
                python["topics"][topic].as_u64(),
                Some(messages.len() as u64),
                "{topic}: {python}"
            );
        }
        assert_eq!(
            python["newest_log_time"].as_u64(),
            Some(newest_unix),
            "{python}"
        );
    }
    (count, newest)
}

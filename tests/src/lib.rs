//! Helpers of the multi-process tests: unique prefixes, the built programs, MCAP reading and the
//! shared-memory leftover check. Every test gets its own prefix, and with it its own iceoryx2
//! domain, so tests run in parallel without seeing each other; a test kills only the processes
//! it started, by pid.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

pub mod fixtures;
pub mod python;
pub mod running;

pub use shmfusion_runtime::bus::file_prefix;

pub mod sources;

/// A prefix no other test, and no earlier run of this test, uses.
pub fn unique_prefix(tag: &str) -> String {
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut prefix = format!("t{}{}x{n}{tag}", std::process::id(), nanos % 100_000);
    prefix.truncate(32);
    prefix
}

/// Path of a program built by this workspace (tests run from `target/<profile>/deps`).
pub fn program(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target directory");
    let path = dir.join(name);
    assert!(
        path.is_file(),
        "{} is not built; run `cargo build --workspace --bins` before the tests (README.md)",
        path.display()
    );
    path
}

/// Runs a program to completion and returns its output.
pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(program(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {name}: {e}"))
}

/// A started process that is killed (by pid) when the test ends, however it ends.
pub struct Started(pub Option<Child>);

impl Started {
    pub fn spawn(name: &str, args: &[&str]) -> Self {
        let child = Command::new(program(name))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        Self(Some(child))
    }

    /// Sends SIGTERM and collects the output.
    pub fn stop(mut self) -> Output {
        let child = self.0.take().expect("running");
        // SAFETY: kill on our own child's pid.
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
        child.wait_with_output().expect("wait for child")
    }

    pub fn wait(mut self) -> Output {
        self.0
            .take()
            .expect("running")
            .wait_with_output()
            .expect("wait for child")
    }
}

impl Drop for Started {
    fn drop(&mut self) {
        if let Some(child) = &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Files of pipeline `prefix` that iceoryx2 left in shared memory or in its directory.
pub fn leftovers(prefix: &str) -> Vec<PathBuf> {
    let start = file_prefix(prefix);
    let mut found = Vec::new();
    let mut visit = vec![
        PathBuf::from("/dev/shm"),
        shmfusion_runtime::bus::iceoryx_root(),
    ];
    while let Some(dir) = visit.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                visit.push(path);
            } else if entry.file_name().to_string_lossy().starts_with(&start) {
                found.push(path);
            }
        }
    }
    found
}

/// One message read back from an MCAP file.
#[derive(Debug, Clone)]
pub struct Logged {
    pub sequence: u32,
    /// The header's `sample_ns` (`CLOCK_MONOTONIC`, as the tests' fault times are) of a JSON
    /// record; the MCAP log time of any other message.
    pub log_time: u64,
    /// The header's `publish_ns`, likewise.
    pub publish_time: u64,
    /// The MCAP log time: the sample time as Unix ns.
    pub unix_log_time: u64,
    /// The message, for a JSON record (`null` for the protobuf well-known messages).
    pub json: serde_json::Value,
}

/// An MCAP file read back: messages by topic, schema encodings by topic, and metadata.
#[derive(Debug, Default)]
pub struct Log {
    pub topics: BTreeMap<String, Vec<Logged>>,
    pub schema_encodings: BTreeMap<String, String>,
    pub message_encodings: BTreeMap<String, String>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

/// Reads every message and metadata record of `path` with the mcap crate's reader.
pub fn read_log(path: &Path) -> anyhow::Result<Log> {
    let bytes = std::fs::read(path)?;
    let mut log = Log::default();
    for message in mcap::MessageStream::new(&bytes)? {
        let message = message?;
        let topic = message.channel.topic.clone();
        log.message_encodings
            .insert(topic.clone(), message.channel.message_encoding.clone());
        if let Some(schema) = &message.channel.schema {
            log.schema_encodings
                .insert(topic.clone(), schema.encoding.clone());
        }
        let json: serde_json::Value = if message.channel.message_encoding == "json" {
            serde_json::from_slice(&message.data)?
        } else {
            serde_json::Value::Null
        };
        let header = |key: &str| json["header"][key].as_u64();
        log.topics.entry(topic).or_default().push(Logged {
            sequence: message.sequence,
            log_time: header("sample_ns").unwrap_or(message.log_time),
            publish_time: header("publish_ns").unwrap_or(message.publish_time),
            unix_log_time: message.log_time,
            json,
        });
    }
    let summary = mcap::Summary::read(&bytes)?.ok_or_else(|| anyhow::anyhow!("no summary"))?;
    for index in &summary.metadata_indexes {
        let record = mcap::read::metadata(&bytes, index)?;
        log.metadata.insert(record.name, record.metadata);
    }
    Ok(log)
}

/// Writes `text` as a configuration file in `dir` and returns its path.
pub fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write config");
    path
}

/// Pids of the live children of `parent` whose command name is `comm` (as /proc shows it, at
/// most 15 characters).
pub fn children_named(parent: u32, comm: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return pids;
    };
    for entry in entries.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // "pid (comm) state ppid ...": comm may hold spaces, so split at the last ')'.
        let Some((head, tail)) = stat.rsplit_once(')') else {
            continue;
        };
        let name = head.split_once('(').map_or("", |(_, n)| n);
        let ppid = tail
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse::<u32>().ok());
        if name == comm && ppid == Some(parent) {
            pids.push(pid);
        }
    }
    pids
}

//! The state file of a running `shmfusion up`: where `shmfusion chaos` (and people) find its
//! children by the pipeline prefix.
//!
//! It lives in the user's runtime directory, `$XDG_RUNTIME_DIR/shmfusion/{prefix}.json`, or
//! `/tmp/shmfusion-{uid}/{prefix}.json` where there is none; the directory is created private
//! (0700). `up` rewrites the file (write to a temporary file, then rename, so a reader never
//! sees half of it) whenever a child starts or restarts, and removes it when it stops. A file
//! left by an `up` that was killed is recognised by its dead `up_pid`.

use std::os::unix::fs::DirBuilderExt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// One child of `up`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ChildState {
    pub name: String,
    pub kind: String,
    /// Its current process id (`None` while it waits for a restart).
    pub pid: Option<u32>,
    pub restarts: u32,
}

/// What a running `up` publishes about itself.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UpState {
    pub prefix: String,
    pub up_pid: u32,
    /// The configuration file, `None` for the embedded default.
    pub config: Option<PathBuf>,
    pub log_dir: PathBuf,
    pub mcap: PathBuf,
    /// The motion epoch of the simulated sensors (`CLOCK_MONOTONIC` ns).
    pub epoch_ns: u64,
    pub children: Vec<ChildState>,
}

/// The state file of pipeline `prefix`.
pub fn state_path(prefix: &str) -> PathBuf {
    shmfusion_runtime::bus::state_dir().join(format!("{prefix}.json"))
}

impl UpState {
    /// Writes the file atomically.
    pub fn write(&self) -> anyhow::Result<()> {
        let path = state_path(&self.prefix);
        let dir = path.parent().unwrap_or(Path::new("/"));
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
        let temporary = path.with_extension(format!("json.{}", std::process::id()));
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(&temporary, text)
            .and_then(|()| std::fs::rename(&temporary, &path))
            .map_err(|e| anyhow::anyhow!("{}: cannot write the state file: {e}", path.display()))
    }

    /// Reads the state of the running `up` of `prefix`.
    pub fn read(prefix: &str) -> anyhow::Result<Self> {
        let path = state_path(prefix);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            anyhow::anyhow!(
                "{}: no running `shmfusion up` for prefix `{prefix}` ({e}); start one, or give \
                 its --prefix",
                path.display()
            )
        })?;
        let state: Self = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: not an `up` state file: {e}", path.display()))?;
        if !process_alive(state.up_pid) {
            anyhow::bail!(
                "{}: the `shmfusion up` that wrote it (pid {}) is gone",
                path.display(),
                state.up_pid
            );
        }
        Ok(state)
    }

    /// The child named `name`.
    pub fn child(&self, name: &str) -> anyhow::Result<&ChildState> {
        self.children
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                let names: Vec<_> = self.children.iter().map(|c| c.name.as_str()).collect();
                anyhow::anyhow!(
                    "no process `{name}` in the pipeline `{}` (it has: {})",
                    self.prefix,
                    names.join(", ")
                )
            })
    }

    /// Removes the file, if it is still this process's.
    pub fn remove(prefix: &str) {
        let path = state_path(prefix);
        let ours = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str::<Self>(&t).ok())
            .is_some_and(|s| s.up_pid == std::process::id());
        if ours {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// Whether a process with this pid exists (signal 0 checks without sending anything).
pub fn process_alive(pid: u32) -> bool {
    // SAFETY: kill with signal 0 only checks for the process.
    unsafe { libc::kill(pid as libc::pid_t, 0) == 0 }
}

/// The parent pid of `pid`, from /proc.
pub fn parent_pid(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (comm) state ppid ...": comm may hold spaces, so split at the last ')'.
    let (_, tail) = stat.rsplit_once(')')?;
    tail.split_whitespace().nth(1)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_file_is_written_read_back_and_removed() {
        let prefix = format!("statetest{}", std::process::id());
        let state = UpState {
            prefix: prefix.clone(),
            up_pid: std::process::id(),
            config: None,
            log_dir: "logs".into(),
            mcap: "logs/x.mcap".into(),
            epoch_ns: 7,
            children: vec![ChildState {
                name: "imu".into(),
                kind: "imu".into(),
                pid: Some(42),
                restarts: 0,
            }],
        };
        state.write().unwrap();
        let back = UpState::read(&prefix).unwrap();
        assert_eq!(back, state);
        assert_eq!(back.child("imu").unwrap().pid, Some(42));
        let missing = back.child("lidar").unwrap_err().to_string();
        assert!(missing.contains("it has: imu"), "{missing}");
        UpState::remove(&prefix);
        let gone = UpState::read(&prefix).unwrap_err().to_string();
        assert!(gone.contains("no running `shmfusion up`"), "{gone}");
        assert_eq!(
            parent_pid(std::process::id()),
            Some(std::os::unix::process::parent_id())
        );
    }
}

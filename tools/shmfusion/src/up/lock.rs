//! One prefix, one pipeline: `up` (and `bench`) holds an exclusive lock on
//! `{state_dir}/{prefix}.lock` for as long as it runs.
//!
//! `flock` rather than a check of the running nodes: two `up` started at the same instant both
//! find no node yet, and both would run, merging into one bus. The lock is taken atomically by
//! one of them; the other is refused, naming the holder's pid (which the holder writes into
//! the file). The kernel drops the lock when its holder exits, however it exits, so a killed
//! `up` leaves nothing that blocks the next one.

use std::fs::File;
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::PathBuf;

/// The held lock of one prefix; released when dropped (or when the process ends).
#[derive(Debug)]
pub struct PrefixLock {
    _file: File,
}

/// The lock file of pipeline `prefix`.
pub fn lock_path(prefix: &str) -> PathBuf {
    shmfusion_runtime::bus::state_dir().join(format!("{prefix}.lock"))
}

impl PrefixLock {
    /// Takes the lock of `prefix`, or says who holds it.
    pub fn acquire(prefix: &str) -> anyhow::Result<Self> {
        let path = lock_path(prefix);
        if let Some(dir) = path.parent() {
            std::fs::DirBuilder::new()
                .recursive(true)
                .mode(0o700)
                .create(dir)
                .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
        }
        let mut file = File::options()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o600)
            .open(&path)
            .map_err(|e| anyhow::anyhow!("{}: cannot open the prefix lock: {e}", path.display()))?;
        // SAFETY: flock on a descriptor this function owns.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            let error = std::io::Error::last_os_error();
            if error.raw_os_error() != Some(libc::EWOULDBLOCK) {
                anyhow::bail!("{}: cannot lock: {error}", path.display());
            }
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            anyhow::bail!(
                "prefix `{prefix}` is in use by another `shmfusion up` (pid {}, lock {}); stop it \
                 or choose another --prefix",
                if holder.is_empty() { "unknown" } else { holder },
                path.display()
            );
        }
        // Ours: say who holds it, for the next one that tries.
        let written = file
            .set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| write!(file, "{}", std::process::id()));
        if let Err(e) = written {
            tracing::debug!("{}: cannot write the holder's pid: {e}", path.display());
        }
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_of_a_prefix_is_refused_naming_the_holder_and_freed_with_it() {
        let prefix = format!("locktest{}", std::process::id());
        let held = PrefixLock::acquire(&prefix).unwrap();
        // flock locks belong to the open file: a second open in this process conflicts too.
        let refused = PrefixLock::acquire(&prefix).unwrap_err().to_string();
        assert!(
            refused.contains(&format!("pid {}", std::process::id())),
            "{refused}"
        );
        drop(held);
        let again = PrefixLock::acquire(&prefix).unwrap();
        drop(again);
        let _ = std::fs::remove_file(lock_path(&prefix));
    }
}

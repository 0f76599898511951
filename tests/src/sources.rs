//! Helpers of the source tests (replay, serial): the recorded data, a counting subscriber and
//! pseudo-terminals.

use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use shm_types::Payload;
use shmfusion_runtime::Subscriber;

use crate::{program, Started};

/// The x-io recording: `$SHMFUSION_DATA/xio-fusion/sensor_data.csv`, or `shared/data/...` in the
/// nearest ancestor of this crate that has it (the repository sits beside `shared/`).
pub fn xio_file() -> PathBuf {
    find_xio_file().unwrap_or_else(|| {
        panic!(
            "{XIO_REL} not found beside any ancestor of {} (set SHMFUSION_DATA)",
            env!("CARGO_MANIFEST_DIR")
        )
    })
}

const XIO_REL: &str = "xio-fusion/sensor_data.csv";

/// The x-io recording where [`xio_file`] looks for it, or `None` when it is not there.
pub fn find_xio_file() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("SHMFUSION_DATA") {
        return Some(PathBuf::from(dir).join(XIO_REL)).filter(|p| p.is_file());
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared/data").join(XIO_REL))
        .find(|p| p.is_file())
}

/// Drains `subscriber` until `want` samples came or `timeout` passed (polling every 2 ms, well
/// inside the 512-sample queue at the rates under test).
pub fn collect<T: Payload>(subscriber: &Subscriber<T>, want: usize, timeout: Duration) -> Vec<T> {
    let mut samples = Vec::with_capacity(want);
    let end = Instant::now() + timeout;
    while samples.len() < want && Instant::now() < end {
        subscriber.drain(|s| samples.push(*s)).expect("drain");
        std::thread::sleep(Duration::from_millis(2));
    }
    samples
}

/// Starts a driver program with JSON logs (so the test can read its final counters).
pub fn spawn_json_logging(name: &str, args: &[&str]) -> Started {
    let child = Command::new(program(name))
        .args(args)
        .env("SHMFUSION_LOG_FORMAT", "json")
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
    Started(Some(child))
}

/// The JSON log records of `stderr` whose message starts with `message`.
pub fn log_records(stderr: &[u8], message: &str) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|record| {
            record["fields"]["message"]
                .as_str()
                .is_some_and(|m| m.starts_with(message))
        })
        .collect()
}

/// A pseudo-terminal: the master end the test writes to, the slave end the driver opens.
pub struct Pty {
    pub master: OwnedFd,
    /// Held open so the slave's settings can be watched and the pty stays alive.
    pub slave: OwnedFd,
    pub slave_path: PathBuf,
}

impl Pty {
    pub fn open() -> Pty {
        let (mut master, mut slave) = (-1, -1);
        // SAFETY: openpty writes two descriptors; name, termios and winsize may be null.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        // Not inherited by the programs the test starts: a driver holding a copy of the master
        // would never see the device go away.
        for fd in [master, slave] {
            // SAFETY: fcntl on descriptors we own.
            unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) };
        }
        // SAFETY: both descriptors were just created and are owned by nobody else.
        let (master, slave) =
            unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        let slave_path =
            std::fs::read_link(format!("/proc/self/fd/{}", slave.as_raw_fd())).expect("slave path");
        Pty {
            master,
            slave,
            slave_path,
        }
    }

    /// Waits until someone (the driver) has put the tty into raw mode: before that, the line
    /// discipline would echo and edit what the test writes.
    pub fn wait_for_raw_mode(&self, timeout: Duration) -> bool {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            // SAFETY: tcgetattr fills a termios for a valid descriptor.
            let mut t: libc::termios = unsafe { std::mem::zeroed() };
            let rc = unsafe { libc::tcgetattr(self.slave.as_raw_fd(), &mut t) };
            if rc == 0 && t.c_lflag & libc::ICANON == 0 {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        false
    }

    /// Writes `bytes` to the master end, whole.
    pub fn write(&self, bytes: &[u8]) {
        let mut rest = bytes;
        while !rest.is_empty() {
            // SAFETY: writes from a valid buffer to our own descriptor.
            let n =
                unsafe { libc::write(self.master.as_raw_fd(), rest.as_ptr().cast(), rest.len()) };
            assert!(n > 0, "write to pty: {}", std::io::Error::last_os_error());
            rest = &rest[n as usize..];
        }
    }
}

/// Points the symlink `link` at `target`, replacing it atomically.
pub fn point_link(link: &Path, target: &Path) {
    let temporary = link.with_extension("new");
    let _ = std::fs::remove_file(&temporary);
    std::os::unix::fs::symlink(target, &temporary).expect("symlink");
    std::fs::rename(&temporary, link).expect("rename symlink");
}

/// Waits until the publish-subscribe service of `channel` published by `owner` exists in
/// pipeline `prefix` (a replay creates it lossless, so it must exist before any subscriber).
pub fn wait_for_service(
    prefix: &str,
    channel: shm_types::Channel,
    owner: &str,
    timeout: Duration,
) -> bool {
    use iceoryx2::prelude::*;
    let config = shmfusion_runtime::bus::iceoryx_config(prefix).expect("prefix");
    let name = shm_types::service_name(prefix, shm_types::LAYOUT_VERSION, channel, owner);
    let name = ServiceName::new(&name).expect("service name");
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if ipc::Service::does_exist(&name, &config, MessagingPattern::PublishSubscribe)
            .unwrap_or(false)
        {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

//! Readiness: a child tells its supervisor that it is subscribed and inside its loop.
//!
//! The protocol is systemd's `sd_notify` reduced to a pipe: the supervisor (`shmfusion up`)
//! creates a pipe per child and passes the write end's descriptor number in
//! [`READY_FD_ENV`]; the child writes [`READY_MESSAGE`] once, when every subscriber it needs is
//! open and it is about to wait for its first sample, then closes the descriptor. `up` starts a
//! publisher only after its readers are ready, so nothing a driver publishes is queued before
//! its reader runs, and nothing is lost to a late subscription.
//!
//! A pipe rather than an iceoryx2 event: it needs no service (readiness comes before the
//! processes agree on anything), it belongs to exactly one child, and its end of file tells
//! the supervisor that a child died before it was ready.

use std::cell::RefCell;
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};

/// The environment variable that names the child's readiness descriptor.
pub const READY_FD_ENV: &str = "SHMFUSION_READY_FD";
/// What a ready child writes.
pub const READY_MESSAGE: &[u8] = b"READY=1\n";

/// The child's side: the descriptor inherited from the supervisor, if any.
#[derive(Debug, Default)]
pub struct Notifier {
    fd: RefCell<Option<File>>,
}

impl Notifier {
    /// Takes the descriptor named by [`READY_FD_ENV`] (none: started by hand, nothing to tell).
    /// The variable is removed, so that a program this process starts does not write to it.
    pub fn from_env() -> Self {
        let fd = std::env::var(READY_FD_ENV)
            .ok()
            .and_then(|v| v.parse::<RawFd>().ok())
            .filter(|&fd| fd > 2 && fd_is_open(fd))
            // SAFETY: the supervisor opened this descriptor for this process alone, and nothing
            // else in the process owns it (it is taken once, here, at start-up).
            .map(|fd| unsafe { File::from_raw_fd(fd) });
        // Called at start-up, before this process starts any thread that reads the environment.
        std::env::remove_var(READY_FD_ENV);
        Self {
            fd: RefCell::new(fd),
        }
    }

    /// Reports readiness, once; later calls do nothing. A supervisor that went away is not
    /// this process's problem: the error is logged, not returned.
    pub fn notify(&self) {
        if let Some(mut file) = self.fd.borrow_mut().take() {
            if let Err(e) = file.write_all(READY_MESSAGE) {
                tracing::debug!("cannot report readiness: {e}");
            }
            tracing::debug!("ready");
        }
    }
}

fn fd_is_open(fd: RawFd) -> bool {
    // SAFETY: F_GETFD only reads the descriptor's flags.
    unsafe { libc::fcntl(fd, libc::F_GETFD) != -1 }
}

/// What [`Watch::poll`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Nothing yet.
    Waiting,
    /// The child reported ready.
    Ready,
    /// The child closed its end without reporting (it exited, or it was started without one).
    Closed,
}

/// The supervisor's side of one child's pipe.
#[derive(Debug)]
pub struct Watch {
    reader: File,
    received: Vec<u8>,
    state: State,
}

/// A pipe for one child: the supervisor's [`Watch`], and the descriptor the child inherits.
pub struct Pipe {
    pub watch: Watch,
    /// The write end, close-on-exec: [`Pipe::inherit_in_child`] clears that flag in the child
    /// only (after `fork`), so no other child holds it open and its end of file is meaningful.
    pub child_end: OwnedFd,
}

impl Pipe {
    pub fn new() -> std::io::Result<Self> {
        let mut fds = [0 as RawFd; 2];
        // SAFETY: `fds` has room for the two descriptors pipe2 writes.
        if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC | libc::O_NONBLOCK) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        // SAFETY: both descriptors were just created and are owned by nobody else.
        let (reader, writer) = unsafe { (File::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
        // The child's end blocks: a child writes its one message and must not see EAGAIN.
        // SAFETY: F_SETFL on a descriptor we own.
        unsafe { libc::fcntl(writer.as_raw_fd(), libc::F_SETFL, 0) };
        Ok(Self {
            watch: Watch {
                reader,
                received: Vec::new(),
                state: State::Waiting,
            },
            child_end: writer,
        })
    }

    /// To be called in the child between `fork` and `exec` (`CommandExt::pre_exec`): keeps
    /// `fd` open across the exec. Async-signal-safe.
    pub fn inherit_in_child(fd: RawFd) -> std::io::Result<()> {
        // SAFETY: fcntl is async-signal-safe and changes only this descriptor's flags.
        if unsafe { libc::fcntl(fd, libc::F_SETFD, 0) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(())
    }
}

impl Watch {
    /// Reads what the child wrote so far, without blocking.
    pub fn poll(&mut self) -> State {
        if self.state != State::Waiting {
            return self.state;
        }
        let mut buf = [0u8; 64];
        loop {
            match self.reader.read(&mut buf) {
                Ok(0) => {
                    self.state = State::Closed;
                    break;
                }
                Ok(n) => {
                    // Bounded: a child that writes more than a message is not waited on for it.
                    if self.received.len() < 256 {
                        self.received.extend_from_slice(&buf[..n]);
                    }
                    if self
                        .received
                        .windows(READY_MESSAGE.len())
                        .any(|w| w == READY_MESSAGE)
                    {
                        self.state = State::Ready;
                        break;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break, // WouldBlock: nothing more for now.
            }
        }
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_watch_sees_the_message_then_stays_ready() {
        let pipe = Pipe::new().unwrap();
        let mut watch = pipe.watch;
        assert_eq!(watch.poll(), State::Waiting);
        let mut child = File::from(pipe.child_end);
        child.write_all(b"READY").unwrap();
        assert_eq!(
            watch.poll(),
            State::Waiting,
            "half a message is not readiness"
        );
        child.write_all(b"=1\n").unwrap();
        drop(child);
        assert_eq!(watch.poll(), State::Ready);
        assert_eq!(watch.poll(), State::Ready);
    }

    #[test]
    fn a_child_that_closes_without_a_word_is_closed() {
        let pipe = Pipe::new().unwrap();
        let mut watch = pipe.watch;
        drop(pipe.child_end);
        assert_eq!(watch.poll(), State::Closed);
    }

    #[test]
    fn a_notifier_writes_once() {
        let pipe = Pipe::new().unwrap();
        let mut watch = pipe.watch;
        let notifier = Notifier {
            fd: RefCell::new(Some(File::from(pipe.child_end))),
        };
        notifier.notify();
        notifier.notify();
        assert_eq!(watch.poll(), State::Ready);
        assert_eq!(watch.received, READY_MESSAGE);
    }
}

//! How a process waits for samples: blocking on iceoryx2 events (the default), or busy-polling.
//!
//! Event mode is what a robot runs: a waiting process sleeps in its WaitSet and costs nothing
//! until a publisher's notify wakes it. Spin mode trades a whole core per waiting process for the
//! wake-up latency of the kernel: publishers send no wake-up events, subscribers skip reading
//! them, and [`crate::Inbox::wait_until`] returns at once so that the caller's drain polls the
//! shared-memory queues. It is chosen per process with `--wait-mode spin`, and must be the same
//! for every process of a pipeline (an event-mode subscriber would never be woken by a
//! spin-mode publisher); `shmfusion bench --mode spin` passes it to all of them.

use std::sync::atomic::{AtomicU8, Ordering};

/// How the waiting loops of this process wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum WaitMode {
    /// Block in the WaitSet until a publisher's wake-up event (the default).
    #[default]
    Event,
    /// Busy-poll the sample queues; no wake-up events are sent or read.
    Spin,
}

impl WaitMode {
    pub fn name(self) -> &'static str {
        match self {
            WaitMode::Event => "event",
            WaitMode::Spin => "spin",
        }
    }
}

impl std::fmt::Display for WaitMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The mode of this process. One value per process, set once at start-up before any port is
/// made, because publishers, subscribers and the inbox must agree on it; a global saves passing
/// it through every constructor of every process.
static MODE: AtomicU8 = AtomicU8::new(0);

/// Sets this process's wait mode; call before creating publishers, subscribers or inboxes.
pub fn set(mode: WaitMode) {
    MODE.store(mode as u8, Ordering::Relaxed);
}

/// This process's wait mode.
pub fn current() -> WaitMode {
    if MODE.load(Ordering::Relaxed) == WaitMode::Spin as u8 {
        WaitMode::Spin
    } else {
        WaitMode::Event
    }
}

/// Whether this process busy-polls.
pub fn spinning() -> bool {
    current() == WaitMode::Spin
}

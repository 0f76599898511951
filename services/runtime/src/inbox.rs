//! Blocking until a channel has news or a deadline passes.
//!
//! A process attaches the wake-up listeners of its subscribers to one iceoryx2 WaitSet and sleeps
//! in it; a publisher's notify wakes it. The deadline is a timer descriptor in the same WaitSet
//! ([`DeadlineTimer`]), so the process listens for samples right up to the deadline and still
//! wakes on it to the microsecond (the WaitSet's own timeout rounds up to milliseconds).
//!
//! In spin mode ([`crate::wait_mode`]) an inbox that watches a channel never blocks:
//! [`Inbox::wait_until`] reports news at once, and the caller's drain of its subscribers is the
//! poll. One that watches nothing sleeps until its deadline in either mode.

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetAttachmentId, WaitSetGuard, WaitSetRunResult};

use crate::clock::{monotonic_ns, sleep_until_ns};
use crate::deadline_timer::DeadlineTimer;
use crate::shutdown::Shutdown;
use crate::wait_mode;

/// How much longer than the deadline the WaitSet's own timeout is: only a safety net, should the
/// timer descriptor ever fail to fire.
const SAFETY_TIMEOUT_NS: u64 = 10_000_000;

/// Why [`Inbox::wait_until`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// A watched channel signalled new samples.
    News,
    /// The deadline passed.
    Deadline,
    /// Shutdown was requested.
    Shutdown,
}

/// What an inbox waits in: the WaitSet and its deadline timer. The loop's scope owns them and
/// the [`Inbox`] borrows them, so the timer's attachment (and every watch guard) lives inside
/// that scope by construction.
pub struct WaitParts {
    waitset: WaitSet<ipc::Service>,
    timer: DeadlineTimer,
}

impl WaitParts {
    pub fn new() -> anyhow::Result<Self> {
        Ok(WaitParts {
            waitset: WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<ipc::Service>()
                .map_err(|e| anyhow::anyhow!("cannot create the WaitSet: {e:?}"))?,
            timer: DeadlineTimer::new()
                .map_err(|e| anyhow::anyhow!("cannot create the deadline timer: {e}"))?,
        })
    }
}

/// The WaitSet of one process, over [`WaitParts`] its loop's scope owns. Create it first, then
/// [`Inbox::watch`] the listeners: the guards it returns keep them attached and must live as
/// long as the loop.
pub struct Inbox<'p> {
    /// Keeps the deadline timer attached to the WaitSet. The timer stays attached for the
    /// inbox's life: attaching it per wait would cost two system calls per wake-up, one of
    /// them between a sample's arrival and its receipt.
    timer_guard: WaitSetGuard<'p, 'p, ipc::Service>,
    waitset: &'p WaitSet<ipc::Service>,
    timer: &'p DeadlineTimer,
    shutdown: Shutdown,
    watched: core::cell::Cell<usize>,
    /// The listeners that woke the last [`Inbox::wait_until`], for [`Inbox::fired`].
    fired: core::cell::RefCell<Vec<WaitSetAttachmentId<ipc::Service>>>,
    spin: bool,
}

impl<'p> Inbox<'p> {
    pub fn new(parts: &'p WaitParts, shutdown: &Shutdown) -> anyhow::Result<Self> {
        let timer_guard = parts
            .waitset
            .attach_notification(&parts.timer)
            .map_err(|e| anyhow::anyhow!("cannot attach the deadline timer: {e:?}"))?;
        Ok(Self {
            timer_guard,
            waitset: &parts.waitset,
            timer: &parts.timer,
            shutdown: shutdown.clone(),
            watched: core::cell::Cell::new(0),
            fired: core::cell::RefCell::new(Vec::new()),
            spin: wait_mode::spinning(),
        })
    }

    /// Wakes this inbox whenever `listener` is notified.
    pub fn watch<'w, 'l>(
        &'w self,
        listener: &'l Listener<ipc::Service>,
    ) -> anyhow::Result<WatchGuard<'w, 'l>> {
        self.watched.set(self.watched.get() + 1);
        self.waitset
            .attach_notification(listener)
            .map_err(|e| anyhow::anyhow!("cannot attach a listener to the WaitSet: {e:?}"))
    }

    /// Whether the listener `guard` watches signalled in the last [`Inbox::wait_until`] that
    /// returned [`Wake::News`]: its wake-ups are then to be consumed
    /// ([`crate::Subscriber::consume_wakeups`]). A process watching several channels consumes
    /// only those, instead of reading every listener (two system calls each) on every wake-up.
    /// Always true in spin mode, where nothing signals and nothing is to be consumed.
    pub fn fired(&self, guard: &WatchGuard<'_, '_>) -> bool {
        self.spin
            || self
                .fired
                .borrow()
                .iter()
                .any(|id| id.has_event_from(guard))
    }

    /// Blocks until news, `deadline_ns` (absolute `CLOCK_MONOTONIC`), or shutdown, whichever
    /// comes first. Pending news is reported at once; consuming it is the caller's job
    /// ([`crate::Subscriber::drain`]), otherwise the next call returns at once again. In spin
    /// mode it returns [`Wake::News`] at once whenever a channel is watched (the caller then
    /// polls the queues); with nothing watched it sleeps until the deadline in either mode.
    pub fn wait_until(&self, deadline_ns: u64) -> anyhow::Result<Wake> {
        self.fired.borrow_mut().clear();
        loop {
            if self.shutdown.requested() {
                return Ok(Wake::Shutdown);
            }
            let now = monotonic_ns();
            if now >= deadline_ns {
                return Ok(Wake::Deadline);
            }
            // Nothing watched (a reader that polls on its own schedule, as the health monitor):
            // only the deadline can end the wait, so it sleeps in either mode. Spinning here had
            // the health monitor burn three quarters of a core in spin mode for nothing.
            if self.watched.get() == 0 {
                sleep_until_ns(deadline_ns);
                continue;
            }
            if self.spin {
                return Ok(Wake::News);
            }
            // The timer wakes the WaitSet at the deadline.
            self.timer
                .arm(deadline_ns)
                .map_err(|e| anyhow::anyhow!("cannot arm the deadline timer: {e}"))?;
            let (mut news, mut due) = (false, false);
            let mut fired = self.fired.borrow_mut();
            let result = self
                .waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&self.timer_guard) {
                            due = true;
                        } else {
                            news = true;
                            fired.push(id);
                        }
                        CallbackProgression::Continue
                    },
                    core::time::Duration::from_nanos(deadline_ns - now + SAFETY_TIMEOUT_NS),
                )
                .map_err(|e| anyhow::anyhow!("WaitSet wait failed: {e:?}"))?;
            drop(fired);
            if due {
                self.timer.clear();
            }
            if news {
                return Ok(Wake::News);
            }
            match result {
                // A signal: loop to look at the shutdown flag.
                WaitSetRunResult::Interrupt | WaitSetRunResult::TerminationRequest => continue,
                // The deadline (or the safety timeout): the loop looks at the clock.
                _ => {}
            }
        }
    }
}

/// What [`Inbox::watch`] returns: keeps one listener attached while it lives.
pub type WatchGuard<'w, 'l> = WaitSetGuard<'w, 'l, ipc::Service>;

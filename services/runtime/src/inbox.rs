//! Blocking until a channel has news or a deadline passes.
//!
//! A process attaches the wake-up listeners of its subscribers to one iceoryx2 WaitSet and sleeps
//! in it; a publisher's notify wakes it. The deadline is a timer descriptor in the same WaitSet
//! ([`DeadlineTimer`]), so the process listens for samples right up to the deadline and still
//! wakes on it to the microsecond (the WaitSet's own timeout rounds up to milliseconds).
//!
//! In spin mode ([`crate::wait_mode`]) nothing blocks: [`Inbox::wait_until`] reports news at
//! once, and the caller's drain of its subscribers is the poll.

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetGuard, WaitSetRunResult};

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

/// The WaitSet of one process. Create it first, then [`Inbox::watch`] the listeners: the
/// guards it returns keep them attached and must live as long as the loop.
pub struct Inbox {
    waitset: WaitSet<ipc::Service>,
    shutdown: Shutdown,
    watched: core::cell::Cell<usize>,
    timer: DeadlineTimer,
    spin: bool,
}

impl Inbox {
    pub fn new(shutdown: &Shutdown) -> anyhow::Result<Self> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| anyhow::anyhow!("cannot create the WaitSet: {e:?}"))?;
        Ok(Self {
            waitset,
            shutdown: shutdown.clone(),
            watched: core::cell::Cell::new(0),
            timer: DeadlineTimer::new()
                .map_err(|e| anyhow::anyhow!("cannot create the deadline timer: {e}"))?,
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

    /// Blocks until news, `deadline_ns` (absolute `CLOCK_MONOTONIC`), or shutdown, whichever
    /// comes first. Pending news is reported at once; consuming it is the caller's job
    /// ([`crate::Subscriber::drain`]), otherwise the next call returns at once again. In spin
    /// mode it returns [`Wake::News`] at once whenever a channel is watched (the caller then
    /// polls the queues), and busy-waits for the deadline otherwise.
    pub fn wait_until(&self, deadline_ns: u64) -> anyhow::Result<Wake> {
        loop {
            if self.shutdown.requested() {
                return Ok(Wake::Shutdown);
            }
            let now = monotonic_ns();
            if now >= deadline_ns {
                return Ok(Wake::Deadline);
            }
            if self.spin {
                if self.watched.get() > 0 {
                    return Ok(Wake::News);
                }
                core::hint::spin_loop();
                continue;
            }
            if self.watched.get() == 0 {
                sleep_until_ns(deadline_ns);
                continue;
            }
            // The timer wakes the WaitSet at the deadline; it is attached for this wait only,
            // because a guard kept in `self` would borrow `self`.
            self.timer
                .arm(deadline_ns)
                .map_err(|e| anyhow::anyhow!("cannot arm the deadline timer: {e}"))?;
            let timer = self
                .waitset
                .attach_notification(&self.timer)
                .map_err(|e| anyhow::anyhow!("cannot attach the deadline timer: {e:?}"))?;
            let (mut news, mut due) = (false, false);
            let result = self
                .waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&timer) {
                            due = true;
                        } else {
                            news = true;
                        }
                        CallbackProgression::Continue
                    },
                    core::time::Duration::from_nanos(deadline_ns - now + SAFETY_TIMEOUT_NS),
                )
                .map_err(|e| anyhow::anyhow!("WaitSet wait failed: {e:?}"))?;
            drop(timer);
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

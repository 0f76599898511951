//! A subscriber that counts what it missed.

use std::cell::RefCell;
use std::collections::HashMap;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use shm_types::Payload;

use crate::bench::Series;
use crate::bus::{Bus, BusError};
use crate::clock::monotonic_ns;
use crate::wait_mode;

/// Sequence bookkeeping per publisher (a service may have more than one: a restarted driver, or
/// a fault injector).
#[derive(Debug, Default, Clone)]
pub struct SequenceTracker {
    last_seq: HashMap<u32, u64>,
    /// The first sequence number received at all: 0 when nothing was lost before the first
    /// receipt (the reader subscribed before its publisher's first sample).
    first_seq: Option<u64>,
    gaps: u64,
    duplicates: u64,
}

impl SequenceTracker {
    /// Records `seq` from `source`; returns how many samples were skipped before it.
    pub fn record(&mut self, source: u32, seq: u64) -> u64 {
        self.first_seq.get_or_insert(seq);
        let skipped = match self.last_seq.get(&source) {
            Some(&last) if seq > last => seq - last - 1,
            // Equal or lower: a duplicate, or the publisher restarted from 0.
            Some(&last) => {
                if seq == last {
                    self.duplicates += 1;
                }
                0
            }
            None => 0,
        };
        self.last_seq.insert(source, seq);
        self.gaps += skipped;
        skipped
    }

    pub fn gaps(&self) -> u64 {
        self.gaps
    }

    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }

    pub fn first_seq(&self) -> Option<u64> {
        self.first_seq
    }
}

/// Receives `T` from the channel of one publishing process.
pub struct Subscriber<T: Payload> {
    service: String,
    owner: String,
    subscriber: IoxSubscriber<ipc::Service, T, ()>,
    /// `None` for a reader that polls on its own schedule ([`Subscriber::polling`]).
    listener: Option<Listener<ipc::Service>>,
    tracker: RefCell<SequenceTracker>,
    /// Receive time minus publish time of every sample, when benchmarking.
    hops: RefCell<Series>,
    /// Spin mode: no wake-up events to consume.
    spin: bool,
}

impl<T: Payload> Subscriber<T> {
    /// Subscribes to the `T` channel of process `owner`, with a wake-up listener for a
    /// [`crate::Inbox`].
    pub fn create(bus: &Bus, owner: &str) -> Result<Self, BusError> {
        Self::open(bus, owner, true)
    }

    /// Subscribes without a wake-up listener, for a reader that drains on its own schedule
    /// (the logger, the health monitor, the controller). Publishers notify every listener of a
    /// channel on every sample, and each `drain` of a listening reader reads its wake-ups: a
    /// listener nobody waits on costs the publisher a system call per sample and the reader
    /// two per drain, for nothing.
    pub fn polling(bus: &Bus, owner: &str) -> Result<Self, BusError> {
        Self::open(bus, owner, false)
    }

    /// Wakes `inbox` whenever this subscriber receives a sample; fails for a
    /// [`Subscriber::polling`] one, which has no wake-ups.
    pub fn watch_in<'w, 'l>(
        &'l self,
        inbox: &'w crate::Inbox<'_>,
    ) -> anyhow::Result<crate::inbox::WatchGuard<'w, 'l>> {
        let listener = self.listener().ok_or_else(|| {
            anyhow::anyhow!(
                "{}: a polling subscriber has no wake-ups to watch",
                self.service()
            )
        })?;
        inbox.watch(listener)
    }

    fn open(bus: &Bus, owner: &str, wakeups: bool) -> Result<Self, BusError> {
        let channel = bus.open_channel::<T>(owner)?;
        let subscriber = channel
            .samples
            .subscriber_builder()
            .buffer_size(crate::bus::SUBSCRIBER_BUFFER)
            .create()
            .map_err(|e| BusError::Port {
                service: channel.name.clone(),
                reason: format!("{e:?}"),
            })?;
        let listener = if wakeups {
            Some(bus.listener(&channel)?)
        } else {
            None
        };
        Ok(Self {
            service: channel.name,
            owner: owner.to_string(),
            subscriber,
            listener,
            tracker: RefCell::new(SequenceTracker::default()),
            hops: RefCell::new(
                Series::new("hop")
                    .label("from", owner)
                    .label("to", bus.process())
                    .label("channel", T::CHANNEL.name()),
            ),
            spin: wait_mode::spinning(),
        })
    }

    pub fn service(&self) -> &str {
        &self.service
    }

    /// The process that publishes this channel.
    pub fn owner(&self) -> &str {
        &self.owner
    }

    /// The wake-up listener, for attaching to a WaitSet (`None` for a polling subscriber).
    pub fn listener(&self) -> Option<&Listener<ipc::Service>> {
        self.listener.as_ref()
    }

    /// Consumes the pending wake-ups, so a WaitSet does not fire again for them. A sample sent
    /// after this raises a new one, so none is lost.
    pub fn consume_wakeups(&self) {
        // (In spin mode publishers raise none, and reading would cost a system call per poll.)
        if let (Some(listener), false) = (&self.listener, self.spin) {
            let _ = listener.try_wait(|_| {});
        }
    }

    /// Hands the queued samples to `f`, oldest first, and returns how many there were. Also
    /// consumes the pending wake-ups first ([`Subscriber::consume_wakeups`]).
    pub fn drain(&self, f: impl FnMut(&T)) -> Result<usize, BusError> {
        self.consume_wakeups();
        self.drain_samples(f)
    }

    /// Drains like [`Subscriber::drain`], but consumes the wake-ups only when this
    /// subscriber's listener, watched in `inbox` as `guard`, woke the last wait: a process
    /// watching many channels reads one listener per wake-up instead of all of them.
    pub fn drain_woken(
        &self,
        inbox: &crate::Inbox,
        guard: &crate::inbox::WatchGuard<'_, '_>,
        f: impl FnMut(&T),
    ) -> Result<usize, BusError> {
        if inbox.fired(guard) {
            self.consume_wakeups();
        }
        self.drain_samples(f)
    }

    /// [`Subscriber::drain`] without consuming the wake-ups: for a reader that consumes them
    /// only on the listeners its WaitSet reported ([`crate::Inbox::fired`]), since reading an
    /// idle listener costs two system calls for nothing.
    ///
    /// One call hands over at most [`crate::bus::SUBSCRIBER_BUFFER`] samples (a full queue):
    /// under a flood faster than the reader, an unbounded drain would never return. Samples
    /// left over are taken by the next call, which the flood's next wake-up brings at once.
    pub fn drain_samples(&self, mut f: impl FnMut(&T)) -> Result<usize, BusError> {
        let mut hops = self.hops.borrow_mut();
        let mut count = 0;
        while count < crate::bus::SUBSCRIBER_BUFFER {
            let sample = self.subscriber.receive().map_err(|e| BusError::Io {
                service: self.service.clone(),
                reason: format!("receive: {e:?}"),
            })?;
            let Some(sample) = sample else { break };
            let payload: &T = &sample;
            let header = payload.header();
            if hops.is_on() {
                hops.record(monotonic_ns().saturating_sub(header.publish_ns));
            }
            self.tracker
                .borrow_mut()
                .record(header.source_id, header.seq);
            f(payload);
            count += 1;
        }
        Ok(count)
    }

    /// The newest queued sample, dropping older ones (for a reader that wants only the latest).
    pub fn latest(&self) -> Result<Option<T>, BusError> {
        let mut newest = None;
        self.drain(|s| newest = Some(*s))?;
        Ok(newest)
    }

    /// Sequence numbers skipped so far.
    pub fn gaps(&self) -> u64 {
        self.tracker.borrow().gaps()
    }

    /// The sequence number of the first sample received (`None`: none yet).
    pub fn first_seq(&self) -> Option<u64> {
        self.tracker.borrow().first_seq()
    }
}

impl<T: Payload> Drop for Subscriber<T> {
    fn drop(&mut self) {
        let gaps = self.gaps();
        self.hops.get_mut().set_label("gaps", gaps);
    }
}

#[cfg(test)]
mod tests {
    use super::SequenceTracker;

    #[test]
    fn gaps_and_duplicates_are_counted_per_publisher() {
        let mut t = SequenceTracker::default();
        assert_eq!(t.record(1, 0), 0);
        assert_eq!(t.record(1, 1), 0);
        assert_eq!(t.record(2, 7), 0); // another publisher's first sample
        assert_eq!(t.record(1, 4), 2);
        assert_eq!(t.record(1, 4), 0);
        assert_eq!(t.record(1, 0), 0); // restarted publisher
        assert_eq!(t.gaps(), 2);
        assert_eq!(t.duplicates(), 1);
        assert_eq!(t.first_seq(), Some(0));
    }
}

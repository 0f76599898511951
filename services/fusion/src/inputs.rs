//! The daemon's sensor inputs: one subscriber per configured sensor, the freshness of each, and
//! its admission gate (the drop policy, [`crate::admission`]).

use std::cell::{Cell, RefCell};

use shm_types::rules::Freshness;
use shm_types::{sensor_status, ImuSample, Payload, SensorKind, SensorPayload};
use shmfusion_config::Config;
use shmfusion_estimators::engine::Sample;
use shmfusion_fusion::samples::EngineSample;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::inbox::WatchGuard;
use shmfusion_runtime::screen::Plausible;
use shmfusion_runtime::{Bus, Inbox, Subscriber};

use crate::admission::{Gate, Refusals, Verdict};

/// Refusals are logged at most this often (per sensor), so a flood does not flood the log too.
const REFUSAL_LOG_PERIOD_NS: u64 = 1_000_000_000;

/// An admitted sample, where the drain loop sends it: IMU samples wait for their tick, every
/// other kind goes to the engine's queue at once.
pub enum Admitted {
    Imu(ImuSample),
    Engine(Sample),
}

/// A payload the daemon subscribes to: its checks, its engine sample, where it goes.
pub trait InputPayload: SensorPayload + Plausible + EngineSample {
    fn admitted(&self) -> Admitted {
        match ImuSample::from_sample(&self.into_sample()) {
            Some(imu) => Admitted::Imu(*imu),
            None => Admitted::Engine(self.engine_sample()),
        }
    }
}

impl<T: SensorPayload + Plausible + EngineSample> InputPayload for T {}

/// One subscribed sensor.
pub struct Input<T: Payload> {
    pub subscriber: Subscriber<T>,
    /// Interior-mutable so that draining needs only `&self`: the WaitSet guards borrow the
    /// subscribers' listeners for as long as the daemon runs.
    pub freshness: RefCell<Freshness>,
    pub gate: RefCell<Gate>,
    /// Refusals at the last log line, and when it was written.
    logged: Cell<(u64, u64)>,
}

impl<T: Payload> Input<T> {
    fn open(bus: &Bus, owner: &str, rate_hz: f64) -> anyhow::Result<Box<dyn AnyInput>>
    where
        T: InputPayload,
    {
        Ok(Box::new(Self {
            subscriber: Subscriber::create(bus, owner)?,
            freshness: RefCell::new(Freshness::new(rate_hz)),
            gate: RefCell::new(Gate::new(rate_hz)),
            logged: Cell::new((0, 0)),
        }))
    }
}

/// What every input is seen as, whatever its payload.
pub trait AnyInput {
    /// Attaches its subscriber's wake-up listener to `inbox`.
    fn watch<'w, 'l>(&'l self, inbox: &'w Inbox) -> anyhow::Result<WatchGuard<'w, 'l>>;
    /// Drains it through its admission gate, handing admitted samples to `keep` (see
    /// [`drain`]).
    fn drain(
        &self,
        inbox: &Inbox,
        guard: &WatchGuard<'_, '_>,
        keep: &mut dyn FnMut(Admitted),
    ) -> anyhow::Result<usize>;
    fn index(&self) -> SensorKind;
    fn owner(&self) -> &str;
    fn freshness(&self) -> Freshness;
    fn refusals(&self) -> Refusals;
    fn logged(&self) -> &Cell<(u64, u64)>;
    fn first_seq(&self) -> Option<u64>;
    fn gaps(&self) -> u64;
}

impl<T: InputPayload> AnyInput for Input<T> {
    fn watch<'w, 'l>(&'l self, inbox: &'w Inbox) -> anyhow::Result<WatchGuard<'w, 'l>> {
        self.subscriber.watch_in(inbox)
    }
    fn drain(
        &self,
        inbox: &Inbox,
        guard: &WatchGuard<'_, '_>,
        keep: &mut dyn FnMut(Admitted),
    ) -> anyhow::Result<usize> {
        drain(self, (inbox, guard), |s| keep(s.admitted()))
    }
    fn index(&self) -> SensorKind {
        T::KIND
    }
    fn owner(&self) -> &str {
        self.subscriber.owner()
    }
    fn freshness(&self) -> Freshness {
        *self.freshness.borrow()
    }
    fn refusals(&self) -> Refusals {
        self.gate.borrow().refusals
    }
    fn logged(&self) -> &Cell<(u64, u64)> {
        &self.logged
    }
    fn first_seq(&self) -> Option<u64> {
        self.subscriber.first_seq()
    }
    fn gaps(&self) -> u64 {
        self.subscriber.gaps()
    }
}

/// Every sensor the daemon reads, one collection whatever their kinds, in file order.
#[derive(Default)]
pub struct Inputs {
    all: Vec<Box<dyn AnyInput>>,
}

impl Inputs {
    /// Subscribes to every sensor process of the configuration.
    pub fn subscribe(bus: &Bus, config: &Config) -> anyhow::Result<Self> {
        let mut all = Vec::new();
        for (process, sensor) in config.sensors() {
            let (name, rate, kind) = (process.name.as_str(), sensor.rate_hz, sensor.kind);
            all.push(shm_types::with_sensor_type!(kind, T => Input::<T>::open(bus, name, rate)?));
        }
        Ok(Inputs { all })
    }

    /// Attaches every subscriber's wake-up listener to `inbox`.
    pub fn watch<'w, 'p, 'l>(
        &'l self,
        inbox: &'w Inbox<'p>,
    ) -> anyhow::Result<Watches<'w, 'p, 'l>> {
        Ok(Watches {
            inbox,
            guards: self
                .all
                .iter()
                .map(|i| i.watch(inbox))
                .collect::<anyhow::Result<_>>()?,
        })
    }

    /// Drains every input once, in file order, handing each admitted sample to `keep`.
    pub fn drain_all(
        &self,
        watches: &Watches<'_, '_, '_>,
        keep: &mut dyn FnMut(Admitted),
    ) -> anyhow::Result<()> {
        for (input, guard) in self.all.iter().zip(&watches.guards) {
            input.drain(watches.inbox, guard, keep)?;
        }
        Ok(())
    }

    fn all(&self) -> impl Iterator<Item = &dyn AnyInput> {
        self.all.iter().map(|i| i.as_ref())
    }

    /// The stale and rejected bits of every sensor at `now_ns` (used bits are the estimator's).
    /// A dead or silent sensor is stale: nothing of it goes into the estimate until it sends
    /// again, and its first admitted sample clears the bit.
    pub fn status_bits(&self, now_ns: u64) -> u32 {
        let mut bits = 0;
        for input in self.all() {
            let f = input.freshness();
            if f.is_stale(now_ns) {
                bits |= sensor_status::bit(input.index(), sensor_status::STALE);
            }
            if f.flagged {
                bits |= sensor_status::bit(input.index(), sensor_status::REJECTED);
            }
        }
        bits
    }

    /// Logs, at most once a second per sensor, what the admission gates refused since the
    /// last line.
    pub fn log_refusals(&self, now_ns: u64) {
        for input in self.all() {
            let refusals = input.refusals();
            let (logged_total, logged_at) = input.logged().get();
            if refusals.total() > logged_total
                && now_ns.saturating_sub(logged_at) >= REFUSAL_LOG_PERIOD_NS
            {
                tracing::warn!(
                    sensor = input.owner(),
                    dropped = refusals.total() - logged_total,
                    totals = %refusals.to_json(),
                    "samples refused"
                );
                input.logged().set((refusals.total(), now_ns));
            }
        }
    }

    /// What every sensor's subscriber received: the first sequence number (0 when nothing was
    /// lost before this daemon read it) and the sequence gaps since, for the daemon's summary.
    pub fn reception_json(&self) -> serde_json::Value {
        self.all()
            .map(|i| {
                let v = serde_json::json!({"first_seq": i.first_seq(), "gaps": i.gaps()});
                (i.owner().to_string(), v)
            })
            .collect::<serde_json::Map<_, _>>()
            .into()
    }

    /// Every sensor's refusals by reason, for the daemon's summary.
    pub fn refusals_json(&self) -> serde_json::Value {
        self.all()
            .map(|i| (i.owner().to_string(), i.refusals().to_json()))
            .collect::<serde_json::Map<_, _>>()
            .into()
    }
}

/// The attachments of every input's listener to the daemon's inbox, in the order of
/// [`Inputs`]; they keep the listeners attached while they live, and tell [`drain`] which
/// listeners woke the last wait.
pub struct Watches<'w, 'p, 'l> {
    pub inbox: &'w Inbox<'p>,
    guards: Vec<WatchGuard<'w, 'l>>,
}

/// Drains `input` through its admission gate, handing admitted samples to `keep`.
///
/// The input's wake-ups are consumed only when its listener (`guard` in `inbox`) woke the last
/// wait: reading the listeners of the silent inputs on every wake-up was a quarter of the
/// daemon's CPU time.
pub fn drain<T: Payload + Plausible>(
    input: &Input<T>,
    (inbox, guard): (&Inbox, &WatchGuard<'_, '_>),
    mut keep: impl FnMut(&T),
) -> anyhow::Result<usize> {
    let mut freshness = input.freshness.borrow_mut();
    let mut gate = input.gate.borrow_mut();
    Ok(input.subscriber.drain_woken(inbox, guard, |sample| {
        match gate.judge(sample, monotonic_ns()) {
            Verdict::Admitted => {
                freshness.accepted(sample.header().sample_ns);
                keep(sample);
            }
            Verdict::Corrupt(_) => freshness.refused(),
            // Well-formed samples that came too fast or too late: the sensor is fine.
            Verdict::OutOfOrder | Verdict::Flood => {}
        }
    })?)
}

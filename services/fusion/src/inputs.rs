//! The daemon's sensor inputs: one subscriber per configured sensor, the freshness of each, and
//! its admission gate (the drop policy, [`crate::admission`]).

use std::cell::{Cell, RefCell};

use shm_types::{
    sensor_status, ClimateSample, GnssFix, ImuSample, MagSample, Payload, RangeSample, SensorIndex,
};
use shmfusion_config::{Config, SensorKind};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::inbox::WatchGuard;
use shmfusion_runtime::screen::Plausible;
use shmfusion_runtime::{Bus, Inbox, Subscriber};

use crate::admission::{Gate, Refusals, Verdict};

/// Refusals are logged at most this often (per sensor), so a flood does not flood the log too.
const REFUSAL_LOG_PERIOD_NS: u64 = 1_000_000_000;

/// Freshness bookkeeping of one sensor.
#[derive(Debug, Clone)]
pub struct Freshness {
    stale_after_ns: u64,
    newest_sample_ns: Option<u64>,
    /// Whether the newest sample failed the plausibility checks.
    pub rejected: bool,
}

impl Freshness {
    /// A sensor is stale when nothing newer than 3 nominal periods (at least 50 ms) arrived.
    pub fn new(rate_hz: f64) -> Self {
        let three_periods = (3e9 / rate_hz) as u64;
        Self {
            stale_after_ns: three_periods.max(50_000_000),
            newest_sample_ns: None,
            rejected: false,
        }
    }

    /// Records a sample; only an accepted one makes the sensor fresh (a stream of corrupt
    /// samples is no more use than silence).
    pub fn saw(&mut self, sample_ns: u64, accepted: bool) {
        if accepted {
            self.newest_sample_ns = Some(
                self.newest_sample_ns
                    .map_or(sample_ns, |t| t.max(sample_ns)),
            );
        }
        self.rejected = !accepted;
    }

    pub fn is_stale(&self, now_ns: u64) -> bool {
        self.newest_sample_ns
            .is_none_or(|t| now_ns.saturating_sub(t) > self.stale_after_ns)
    }
}

/// One subscribed sensor.
pub struct Input<T: Payload> {
    pub index: SensorIndex,
    pub subscriber: Subscriber<T>,
    /// Interior-mutable so that draining needs only `&self`: the WaitSet guards borrow the
    /// subscribers' listeners for as long as the daemon runs.
    pub freshness: RefCell<Freshness>,
    pub gate: RefCell<Gate>,
    /// Refusals at the last log line, and when it was written.
    logged: Cell<(u64, u64)>,
}

impl<T: Payload> Input<T> {
    fn open(bus: &Bus, owner: &str, index: SensorIndex, rate_hz: f64) -> anyhow::Result<Self> {
        Ok(Self {
            index,
            subscriber: Subscriber::create(bus, owner)?,
            freshness: RefCell::new(Freshness::new(rate_hz)),
            gate: RefCell::new(Gate::new(rate_hz)),
            logged: Cell::new((0, 0)),
        })
    }
}

/// What every input is seen as, whatever its payload.
trait AnyInput {
    fn index(&self) -> SensorIndex;
    fn owner(&self) -> &str;
    fn freshness(&self) -> Freshness;
    fn refusals(&self) -> Refusals;
    fn logged(&self) -> &Cell<(u64, u64)>;
    fn first_seq(&self) -> Option<u64>;
    fn gaps(&self) -> u64;
}

impl<T: Payload> AnyInput for Input<T> {
    fn index(&self) -> SensorIndex {
        self.index
    }
    fn owner(&self) -> &str {
        self.subscriber.owner()
    }
    fn freshness(&self) -> Freshness {
        self.freshness.borrow().clone()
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

/// Every sensor the daemon reads.
#[derive(Default)]
pub struct Inputs {
    pub imu: Vec<Input<ImuSample>>,
    pub magnetometer: Vec<Input<MagSample>>,
    pub climate: Vec<Input<ClimateSample>>,
    pub ultrasonic: Vec<Input<RangeSample>>,
    pub gnss: Vec<Input<GnssFix>>,
}

impl Inputs {
    /// Subscribes to every sensor process of the configuration.
    pub fn subscribe(bus: &Bus, config: &Config) -> anyhow::Result<Self> {
        let mut inputs = Inputs::default();
        for (process, sensor) in config.sensors() {
            let (name, rate) = (process.name.as_str(), sensor.rate_hz);
            match sensor.kind {
                SensorKind::Imu => inputs
                    .imu
                    .push(Input::open(bus, name, SensorIndex::Imu, rate)?),
                SensorKind::Magnetometer => inputs.magnetometer.push(Input::open(
                    bus,
                    name,
                    SensorIndex::Magnetometer,
                    rate,
                )?),
                SensorKind::Climate => {
                    inputs
                        .climate
                        .push(Input::open(bus, name, SensorIndex::Climate, rate)?)
                }
                SensorKind::Ultrasonic => {
                    inputs
                        .ultrasonic
                        .push(Input::open(bus, name, SensorIndex::Ultrasonic, rate)?)
                }
                SensorKind::Gnss => {
                    inputs
                        .gnss
                        .push(Input::open(bus, name, SensorIndex::Gnss, rate)?)
                }
            }
        }
        Ok(inputs)
    }

    /// Attaches every subscriber's wake-up listener to `inbox`.
    pub fn watch<'w, 'l>(&'l self, inbox: &'w Inbox) -> anyhow::Result<Watches<'w, 'l>> {
        Ok(Watches {
            inbox,
            imu: watch_all(inbox, &self.imu)?,
            magnetometer: watch_all(inbox, &self.magnetometer)?,
            climate: watch_all(inbox, &self.climate)?,
            ultrasonic: watch_all(inbox, &self.ultrasonic)?,
            gnss: watch_all(inbox, &self.gnss)?,
        })
    }

    fn all(&self) -> impl Iterator<Item = &dyn AnyInput> {
        let imu = self.imu.iter().map(|i| i as &dyn AnyInput);
        imu.chain(self.magnetometer.iter().map(|i| i as &dyn AnyInput))
            .chain(self.climate.iter().map(|i| i as &dyn AnyInput))
            .chain(self.ultrasonic.iter().map(|i| i as &dyn AnyInput))
            .chain(self.gnss.iter().map(|i| i as &dyn AnyInput))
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
            if f.rejected {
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

/// The attachments of every input's listener to the daemon's inbox, per kind in the order of
/// [`Inputs`]; they keep the listeners attached while they live, and tell [`drain`] which
/// listeners woke the last wait.
pub struct Watches<'w, 'l> {
    pub inbox: &'w Inbox,
    pub imu: Vec<WatchGuard<'w, 'l>>,
    pub magnetometer: Vec<WatchGuard<'w, 'l>>,
    pub climate: Vec<WatchGuard<'w, 'l>>,
    pub ultrasonic: Vec<WatchGuard<'w, 'l>>,
    pub gnss: Vec<WatchGuard<'w, 'l>>,
}

fn watch_all<'w, 'l, T: Payload>(
    inbox: &'w Inbox,
    inputs: &'l [Input<T>],
) -> anyhow::Result<Vec<WatchGuard<'w, 'l>>> {
    inputs
        .iter()
        .map(|i| inbox.watch_subscriber(&i.subscriber))
        .collect()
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
                freshness.saw(sample.header().sample_ns, true);
                keep(sample);
            }
            Verdict::Corrupt(_) => freshness.saw(sample.header().sample_ns, false),
            // Well-formed samples that came too fast or too late: the sensor is fine.
            Verdict::OutOfOrder | Verdict::Flood => {}
        }
    })?)
}

#[cfg(test)]
mod tests {
    use super::Freshness;

    #[test]
    fn a_sensor_is_stale_after_three_periods_or_fifty_milliseconds() {
        let mut f = Freshness::new(200.0);
        assert!(f.is_stale(0), "never seen is stale");
        f.saw(1_000_000_000, true);
        assert!(!f.is_stale(1_040_000_000));
        assert!(f.is_stale(1_051_000_000));
        let mut slow = Freshness::new(5.0);
        slow.saw(0, true);
        assert!(!slow.is_stale(590_000_000));
        assert!(slow.is_stale(601_000_000));
        slow.saw(700_000_000, false);
        assert!(slow.rejected);
    }
}

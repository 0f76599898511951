//! The daemon's sensor inputs: one subscriber per configured sensor, the freshness of each, and
//! the samples waiting for the next tick.

use std::cell::RefCell;

use shm_types::{
    sensor_status, ClimateSample, GnssFix, ImuSample, MagSample, Payload, RangeSample, SensorIndex,
};
use shmfusion_config::{Config, SensorKind};
use shmfusion_runtime::{Bus, Inbox, Subscriber};

/// IMU samples kept for one tick at most; a flood beyond this drops the oldest (and counts them),
/// so a tick's work stays bounded.
pub const MAX_PENDING_IMU: usize = 256;

/// Freshness bookkeeping of one sensor.
#[derive(Debug, Clone)]
pub struct Freshness {
    stale_after_ns: u64,
    newest_sample_ns: Option<u64>,
    /// Whether the newest sample failed the plausibility checks.
    pub rejected: bool,
    pub rejected_total: u64,
}

impl Freshness {
    /// A sensor is stale when nothing newer than 3 nominal periods (at least 50 ms) arrived.
    pub fn new(rate_hz: f64) -> Self {
        let three_periods = (3e9 / rate_hz) as u64;
        Self {
            stale_after_ns: three_periods.max(50_000_000),
            newest_sample_ns: None,
            rejected: false,
            rejected_total: 0,
        }
    }

    pub fn saw(&mut self, sample_ns: u64, accepted: bool) {
        self.newest_sample_ns = Some(
            self.newest_sample_ns
                .map_or(sample_ns, |t| t.max(sample_ns)),
        );
        self.rejected = !accepted;
        if !accepted {
            self.rejected_total += 1;
        }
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
}

impl<T: Payload> Input<T> {
    fn open(bus: &Bus, owner: &str, index: SensorIndex, rate_hz: f64) -> anyhow::Result<Self> {
        Ok(Self {
            index,
            subscriber: Subscriber::create(bus, owner)?,
            freshness: RefCell::new(Freshness::new(rate_hz)),
        })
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
    pub fn watch<'w, 'l>(
        &'l self,
        inbox: &'w Inbox,
    ) -> anyhow::Result<Vec<shmfusion_runtime::inbox::WatchGuard<'w, 'l>>> {
        let mut guards = Vec::new();
        let listeners = self
            .imu
            .iter()
            .map(|i| i.subscriber.listener())
            .chain(self.magnetometer.iter().map(|i| i.subscriber.listener()))
            .chain(self.climate.iter().map(|i| i.subscriber.listener()))
            .chain(self.ultrasonic.iter().map(|i| i.subscriber.listener()))
            .chain(self.gnss.iter().map(|i| i.subscriber.listener()));
        for listener in listeners {
            guards.push(inbox.watch(listener)?);
        }
        Ok(guards)
    }

    /// The stale and rejected bits of every sensor at `now_ns` (used bits are the estimator's).
    pub fn status_bits(&self, now_ns: u64) -> u32 {
        let mut bits = 0;
        let mut add = |index: SensorIndex, f: &Freshness| {
            if f.is_stale(now_ns) {
                bits |= sensor_status::bit(index, sensor_status::STALE);
            }
            if f.rejected {
                bits |= sensor_status::bit(index, sensor_status::REJECTED);
            }
        };
        self.imu
            .iter()
            .for_each(|i| add(i.index, &i.freshness.borrow()));
        self.magnetometer
            .iter()
            .for_each(|i| add(i.index, &i.freshness.borrow()));
        self.climate
            .iter()
            .for_each(|i| add(i.index, &i.freshness.borrow()));
        self.ultrasonic
            .iter()
            .for_each(|i| add(i.index, &i.freshness.borrow()));
        self.gnss
            .iter()
            .for_each(|i| add(i.index, &i.freshness.borrow()));
        bits
    }
}

/// Drains `input`, marking each sample accepted or not by `check`, and handing accepted ones
/// to `keep`.
pub fn drain<T: Payload>(
    input: &Input<T>,
    check: impl Fn(&T) -> bool,
    mut keep: impl FnMut(&T),
) -> anyhow::Result<usize> {
    let mut freshness = input.freshness.borrow_mut();
    Ok(input.subscriber.drain(|sample| {
        let accepted = check(sample);
        freshness.saw(sample.header().sample_ns, accepted);
        if accepted {
            keep(sample);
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
        assert!(slow.rejected && slow.rejected_total == 1);
    }
}

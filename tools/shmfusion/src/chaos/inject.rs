//! The actions that publish: flood and corrupt. A node of its own (`chaos-{pid}`) opens the
//! target sensor's service and publishes next to the driver; its samples carry the chaos
//! process's source id, as a second, misbehaving publisher would.

use shm_types::{
    ClimateSample, CorruptCounts, GnssFix, ImuSample, MagSample, OdometrySample, Payload,
    RangeSample, SensorPayload,
};
use shmfusion_config::Role;
use shmfusion_drivers::sim::SimSource;
use shmfusion_runtime::clock::{monotonic_ns, sleep_until_ns};
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::{Bus, Publisher, Schedule, Shutdown};

use super::Target;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Plausible simulated samples, too many of them.
    Flood,
    /// Corrupt samples, one kind of corruption after the other.
    Corrupt,
}

/// A value clearly beyond anything any sensor measures.
const OUT_OF_RANGE: f64 = 1e9;
/// How far back a time-going-backwards sample claims to be.
const BACKWARDS_NS: u64 = 1_000_000_000;

/// The main measured number of a payload: the one corrupt samples break.
trait Measured: Payload {
    fn measured(&mut self) -> &mut f64;
}

impl Measured for ImuSample {
    fn measured(&mut self) -> &mut f64 {
        &mut self.specific_force_m_s2[0]
    }
}
impl Measured for MagSample {
    fn measured(&mut self) -> &mut f64 {
        &mut self.field_ut[0]
    }
}
impl Measured for ClimateSample {
    fn measured(&mut self) -> &mut f64 {
        &mut self.pressure_pa
    }
}
impl Measured for RangeSample {
    fn measured(&mut self) -> &mut f64 {
        &mut self.speed_of_sound_m_s
    }
}
impl Measured for GnssFix {
    fn measured(&mut self) -> &mut f64 {
        &mut self.latitude_rad
    }
}
impl Measured for OdometrySample {
    fn measured(&mut self) -> &mut f64 {
        &mut self.forward_speed_m_s
    }
}

/// Floods or corrupts the target sensor's channel at `rate_hz` for `duration_s`.
pub fn run(
    target: &Target,
    kind: Kind,
    rate_hz: f64,
    duration_s: f64,
) -> anyhow::Result<serde_json::Value> {
    let Some(Role::Sensor(sensor)) = target.config.process(target.name).map(|p| &p.role) else {
        anyhow::bail!("`{}` is not a sensor driver", target.name);
    };
    let bus = Bus::open(
        &target.state.prefix,
        &format!("chaos-{}", std::process::id()),
    )?;
    // The flood is the driver's own simulated sensor (same trajectory, same epoch, its own
    // random stream), so only its rate gives it away.
    let source = SimSource::new(
        &format!("chaos-{}", target.name),
        &sensor.sim,
        sensor.sim_device(),
        rate_hz,
        target.state.epoch_ns,
    );
    let job = Job {
        bus: &bus,
        target: target.name,
        kind,
        rate_hz,
        duration_s,
    };
    let report = shm_types::with_sensor_type!(sensor.kind, T => job.publish::<T>(source));
    bus.close();
    report
}

struct Job<'a> {
    bus: &'a Bus,
    target: &'a str,
    kind: Kind,
    rate_hz: f64,
    duration_s: f64,
}

impl Job<'_> {
    fn publish<T: Measured + SensorPayload>(
        &self,
        mut source: SimSource,
    ) -> anyhow::Result<serde_json::Value> {
        let mut publisher = Publisher::<T>::create_for(self.bus, self.target)?;
        let shutdown = Shutdown::install()?;
        let start_ns = monotonic_ns();
        let end_ns = start_ns + (self.duration_s * 1e9) as u64;
        let mut schedule = Schedule::new(start_ns, self.rate_hz);
        let mut corrupt = CorruptCounts::default();
        let mut sent = 0u64;
        let mut newest_ns = start_ns;
        tracing::info!(
            service = publisher.service(),
            rate_hz = self.rate_hz,
            kind = ?self.kind,
            "injecting"
        );
        loop {
            let now = monotonic_ns();
            if now >= end_ns || shutdown.requested() {
                break;
            }
            match schedule.due(now) {
                Due::Wait { deadline_ns } => {
                    sleep_until_ns(deadline_ns.min(end_ns));
                }
                Due::Tick { .. } => {
                    let Some(mut sample) = T::from_sample(&source.acquire(now).0).copied() else {
                        anyhow::bail!(
                            "`{}`'s simulated preset does not match its sensor kind",
                            self.target
                        );
                    };
                    sample.header_mut().sample_ns = now;
                    if self.kind == Kind::Corrupt {
                        match sent % 5 {
                            0 => {
                                *sample.measured() = f64::NAN;
                                corrupt.non_finite += 1;
                            }
                            1 => {
                                *sample.measured() = f64::INFINITY;
                                corrupt.non_finite += 1;
                            }
                            2 => {
                                *sample.measured() = OUT_OF_RANGE;
                                corrupt.out_of_range += 1;
                            }
                            // Repeats the sequence number of the out-of-range sample, whose
                            // time was in order.
                            3 => {
                                publisher.repeat_last_seq();
                                corrupt.duplicate_seq += 1;
                            }
                            _ => {
                                sample.header_mut().sample_ns =
                                    newest_ns.saturating_sub(BACKWARDS_NS);
                                corrupt.time_backwards += 1;
                            }
                        }
                    }
                    newest_ns = newest_ns.max(sample.header().sample_ns);
                    publisher.publish(sample)?;
                    sent += 1;
                }
            }
        }
        let wall_s = (monotonic_ns() - start_ns) as f64 * 1e-9;
        Ok(serde_json::json!({
            "service": publisher.service(),
            "at_ns": start_ns,
            "end_ns": monotonic_ns(),
            "published": sent,
            "rate_hz": self.rate_hz,
            "achieved_rate_hz": sent as f64 / wall_s,
            "corrupt": {
                "non_finite": corrupt.non_finite,
                "out_of_range": corrupt.out_of_range,
                "time_backwards": corrupt.time_backwards,
                "duplicate_seq": corrupt.duplicate_seq,
            },
        }))
    }
}

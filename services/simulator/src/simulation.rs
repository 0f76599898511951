//! The offline simulation: every sensor of a rig sampled on its own fixed-rate clock from one
//! trajectory, merged in time order. No IPC, no wall clock: it runs as fast as it computes and
//! the same seed gives the same records.

use crate::presets::SensorSettings;
use shm_types::SensorSample;

use crate::sensor::SimSensor;
use crate::trajectory::Trajectory;
use crate::truth::Truth;

/// One sensor of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSensor {
    /// Names the sensor's random stream and its `source` column.
    pub name: String,
    pub rate_hz: f64,
    pub settings: SensorSettings,
}

/// One sample with the truth at its instant.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRecord {
    /// Nanoseconds since the motion epoch; also the header's `sample_ns`.
    pub t_ns: u64,
    /// The sensor's name.
    pub source: String,
    /// The measurement, its header's `seq` counting this sensor's samples from 0.
    pub measurement: SensorSample,
    pub truth: Truth,
}

struct Clocked {
    name: String,
    period_ns: u64,
    next_tick: u64,
    /// Time of the next sample and of the previous one, ns.
    next_ns: u64,
    last_ns: Option<u64>,
    /// Random packet intervals (min, max), ns, with their own stream; `None`: fixed rate.
    jitter: Option<((u64, u64), rand_chacha::ChaCha20Rng)>,
    sensor: SimSensor,
}

impl Clocked {
    /// Moves on to the next sample time.
    fn advance(&mut self) {
        self.last_ns = Some(self.next_ns);
        self.next_tick += 1;
        self.next_ns = match &mut self.jitter {
            None => self.next_tick * self.period_ns,
            Some(((low, high), rng)) => {
                use rand::RngExt;
                self.next_ns + rng.random_range(*low..=*high)
            }
        };
    }
}

/// The records of `rig` on `trajectory` from t = 0 up to (excluding) `duration_s`.
pub struct Simulation {
    trajectory: Trajectory,
    sensors: Vec<Clocked>,
    end_ns: u64,
}

impl Simulation {
    /// Rates must be positive and finite (the config and the CLI check them).
    pub fn new(
        trajectory: Trajectory,
        rig: Vec<RigSensor>,
        seed: u64,
        device_errors: bool,
        duration_s: f64,
    ) -> Self {
        let sensors = rig
            .into_iter()
            .map(|s| {
                let jitter = match &s.settings {
                    SensorSettings::Imu(imu) => imu.packet_interval_s.map(|(low, high)| {
                        let ns = |x: f64| ((x * 1e9).round() as u64).max(1);
                        let range = (ns(low), ns(high).max(ns(low)));
                        (
                            range,
                            crate::rng::stream(seed, &format!("{}/clock", s.name)),
                        )
                    }),
                    _ => None,
                };
                Clocked {
                    period_ns: ((1e9 / s.rate_hz).round() as u64).max(1),
                    next_tick: 0,
                    next_ns: 0,
                    last_ns: None,
                    jitter,
                    sensor: SimSensor::new(s.settings, &s.name, seed, device_errors),
                    name: s.name,
                }
            })
            .collect();
        Self {
            trajectory,
            sensors,
            end_ns: (duration_s.max(0.0) * 1e9).round() as u64,
        }
    }

    /// Nanoseconds of simulated time covered, for progress bars.
    pub fn end_ns(&self) -> u64 {
        self.end_ns
    }
}

impl Iterator for Simulation {
    type Item = SimRecord;

    fn next(&mut self) -> Option<SimRecord> {
        // The earliest next sample; ties go to the sensor listed first.
        let clocked = self.sensors.iter_mut().min_by_key(|c| c.next_ns)?;
        let t_ns = clocked.next_ns;
        if t_ns >= self.end_ns {
            return None;
        }
        let truth = self.trajectory.truth(t_ns as f64 * 1e-9);
        // The step the sensor's errors evolve over: the nominal period, or the packet interval.
        let step_ns = match (&clocked.jitter, clocked.last_ns) {
            (Some(_), Some(last)) => t_ns - last,
            _ => clocked.period_ns,
        };
        let mut measurement = clocked.sensor.sample(&truth, step_ns as f64 * 1e-9);
        let header = measurement.header_mut();
        header.seq = clocked.next_tick;
        header.sample_ns = t_ns;
        header.publish_ns = t_ns;
        clocked.advance();
        Some(SimRecord {
            t_ns,
            source: clocked.name.clone(),
            measurement,
            truth,
        })
    }
}

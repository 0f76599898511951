//! The offline simulation: every sensor of a rig sampled on its own fixed-rate clock from one
//! trajectory, merged in time order. No IPC, no wall clock: it runs as fast as it computes and
//! the same seed gives the same records.

use crate::presets::SensorSettings;
use crate::sensor::{Measurement, SimSensor};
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
    pub measurement: Measurement,
    pub truth: Truth,
}

struct Clocked {
    name: String,
    period_ns: u64,
    next_tick: u64,
    sensor: SimSensor,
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
            .map(|s| Clocked {
                period_ns: ((1e9 / s.rate_hz).round() as u64).max(1),
                next_tick: 0,
                sensor: SimSensor::new(s.settings, &s.name, seed, device_errors),
                name: s.name,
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
        let clocked = self
            .sensors
            .iter_mut()
            .min_by_key(|c| c.next_tick * c.period_ns)?;
        let t_ns = clocked.next_tick * clocked.period_ns;
        if t_ns >= self.end_ns {
            return None;
        }
        let truth = self.trajectory.truth(t_ns as f64 * 1e-9);
        let mut measurement = clocked
            .sensor
            .sample(&truth, clocked.period_ns as f64 * 1e-9);
        let header = measurement.header_mut();
        header.seq = clocked.next_tick;
        header.sample_ns = t_ns;
        header.publish_ns = t_ns;
        clocked.next_tick += 1;
        Some(SimRecord {
            t_ns,
            source: clocked.name.clone(),
            measurement,
            truth,
        })
    }
}

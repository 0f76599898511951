//! The polling program as a slot table, and the loader a polling loop takes it from:
//! `shmfusion plan-rates --json > plan.json`, then `PollingProgram::load("plan.json")` and poll
//! `sensor_at(tick)` at every tick of `tick_hz`. The pipeline's configuration loads it this way
//! for its top-level `polling_program` (the drivers then sample at their `slots_of`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{RatePlan, Sensor, Variant};

/// One slot of the cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slot {
    pub slot: u32,
    /// Offset from the start of the cycle at the program's slot rate.
    pub time_s: f64,
    pub sensor: String,
}

/// The slots of a variant's placement, at its slot rate f_Σ2.
pub fn slots(variant: &Variant, sensors: &[Sensor]) -> Vec<Slot> {
    variant
        .slots
        .iter()
        .enumerate()
        .map(|(t, &s)| Slot {
            slot: t as u32,
            time_s: t as f64 / variant.f_sum2_hz,
            sensor: sensors[s].name.clone(),
        })
        .collect()
}

/// Largest plan file read: a program of tens of thousands of slots is well under it.
pub const MAX_PLAN_BYTES: u64 = 16 * 1024 * 1024;

/// A cycle of polls repeated at a fixed slot rate.
#[derive(Debug, Clone, PartialEq)]
pub struct PollingProgram {
    /// Slots per second (f_Σ2 of the chosen variant).
    pub tick_hz: f64,
    /// Sensor polled in each slot of the cycle.
    pub slots: Vec<String>,
}

impl PollingProgram {
    /// From the JSON that `shmfusion plan-rates --json` prints.
    pub fn from_plan_json(text: &str) -> Result<Self, String> {
        let plan: RatePlan =
            serde_json::from_str(text).map_err(|e| format!("not a plan-rates output: {e}"))?;
        Self::from_plan(&plan)
    }

    /// Reads and checks a plan file; errors name the file. A file larger than
    /// [`MAX_PLAN_BYTES`] is refused before it is read.
    pub fn load(path: &Path) -> Result<Self, String> {
        use std::io::Read;
        let cannot = |e: std::io::Error| format!("{}: cannot read: {e}", path.display());
        let file = std::fs::File::open(path).map_err(cannot)?;
        let mut text = String::new();
        file.take(MAX_PLAN_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(cannot)?;
        if text.len() as u64 > MAX_PLAN_BYTES {
            return Err(format!(
                "{}: larger than {MAX_PLAN_BYTES} bytes: not a plan-rates output",
                path.display()
            ));
        }
        Self::from_plan_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn from_plan(plan: &RatePlan) -> Result<Self, String> {
        let tick_hz = plan.best.f_sum2_hz;
        if !(tick_hz.is_finite() && tick_hz > 0.0) {
            return Err(format!("best.f_sum2_hz must be a rate > 0, got {tick_hz}"));
        }
        if plan.program.is_empty() {
            return Err("program: empty slot table".into());
        }
        for (i, slot) in plan.program.iter().enumerate() {
            if slot.slot as usize != i {
                return Err(format!("program[{i}]: slot {} out of order", slot.slot));
            }
            if slot.sensor.is_empty() {
                return Err(format!("program[{i}]: empty sensor name"));
            }
            // The slot index and the slot rate define the time; a time_s that disagrees (a
            // hand-edited file) would leave two meanings of the same slot.
            let at = f64::from(slot.slot) / tick_hz;
            let off = (slot.time_s - at).abs();
            if off.is_nan() || off > 1e-9 + 1e-9 * at {
                return Err(format!(
                    "program[{i}]: time_s {} is not slot {} at {tick_hz} Hz ({at} s)",
                    slot.time_s, slot.slot
                ));
            }
        }
        if plan.program.len() != plan.best.l_sum as usize {
            return Err(format!(
                "program has {} slots but best.l_sum is {}",
                plan.program.len(),
                plan.best.l_sum
            ));
        }
        Ok(Self {
            tick_hz,
            slots: plan.program.iter().map(|s| s.sensor.clone()).collect(),
        })
    }

    /// Length of one cycle (s).
    pub fn cycle_s(&self) -> f64 {
        self.slots.len() as f64 / self.tick_hz
    }

    /// The sensors of the program, in order of their first slot.
    pub fn sensors(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for name in &self.slots {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
        names
    }

    /// The slots (indices into the cycle) at which `sensor` is polled, ascending; empty for a
    /// sensor the program does not poll.
    pub fn slots_of(&self, sensor: &str) -> Vec<u32> {
        (0..self.slots.len() as u32)
            .filter(|&t| self.slots[t as usize] == sensor)
            .collect()
    }

    /// The longest interval between consecutive polls of `sensor`, counting across the end of
    /// the cycle, in slots (the cycle length for a sensor polled once, 0 for one not polled).
    pub fn largest_gap_slots(&self, sensor: &str) -> u32 {
        // Sensor 0 is `sensor`, every other slot sensor 1: the placement's own gap measure.
        let marks: Vec<usize> = self
            .slots
            .iter()
            .map(|s| usize::from(s != sensor))
            .collect();
        super::placement::largest_gaps(&marks, 1)[0] as u32
    }

    /// The sensor to poll at tick n (counted from the start of the first cycle).
    pub fn sensor_at(&self, tick: u64) -> &str {
        &self.slots[(tick % self.slots.len() as u64) as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rates::plan;

    #[test]
    fn round_trip_through_the_json() {
        let sensors = crate::rates::parse_rates("a=10,b=20,c=20").unwrap();
        let plan = plan(&sensors, &[]).unwrap();
        let json = serde_json::to_string(&plan).unwrap();
        let program = PollingProgram::from_plan_json(&json).unwrap();
        assert_eq!(program.slots.len(), plan.best.l_sum as usize);
        assert_eq!(program.tick_hz, plan.best.f_sum2_hz);
        assert_eq!(
            program.sensor_at(program.slots.len() as u64),
            program.sensor_at(0)
        );
        let a_polls = program.slots.iter().filter(|s| *s == "a").count();
        assert_eq!(a_polls, 1);
        assert!(PollingProgram::from_plan_json("{}")
            .unwrap_err()
            .contains("not a plan-rates output"));
        assert_eq!(program.sensors().len(), 3);
        assert_eq!(program.slots_of("a").len(), 1);
        assert_eq!(program.largest_gap_slots("a"), program.slots.len() as u32);
        assert_eq!(program.largest_gap_slots("nobody"), 0);
        let mut moved = plan.clone();
        moved.program[1].time_s += 1e-3;
        assert!(PollingProgram::from_plan(&moved)
            .unwrap_err()
            .contains("program[1]: time_s"));
        let mut broken = plan.clone();
        broken.program.pop();
        assert!(PollingProgram::from_plan(&broken)
            .unwrap_err()
            .contains("slots but"));
    }
}

//! What a simulated sensor follows and which device it simulates (`[process.sim]`).

use std::path::PathBuf;

use shmfusion_sim::{Preset, Scenario, Trajectory};

use super::kind::{sensor_channel, SensorKind};

/// The trajectory every simulated sensor follows when its `sim` table names none.
pub const DEFAULT_SIM_SCENARIO: Scenario = Scenario::Tilt;

/// The seed of a simulated sensor without one.
pub const DEFAULT_SIM_SEED: u64 = 1;

/// A simulated sensor's settings (`[process.sim]`).
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    pub scenario: SimScenario,
    /// The simulated device; its channel is the sensor kind's.
    pub preset: Preset,
    /// Seeds the sensor's random stream (with the process name, so two processes differ).
    pub seed: u64,
    /// Apply the device's deterministic calibration errors (scale, cross-axis, bias,
    /// g-sensitivity, hard and soft iron), which the fusion daemon's calibration undoes.
    pub device_errors: bool,
    /// Local gravity, m/s²: the configuration's `[site]` (not a key of the sim table).
    pub gravity_m_s2: f64,
}

impl SimSettings {
    /// The trajectory this sensor follows: the scenario (drawn from the seed when random)
    /// under the site's gravity.
    pub fn trajectory(&self) -> Trajectory {
        self.scenario
            .trajectory(self.seed)
            .with_gravity(self.gravity_m_s2)
    }

    /// What a sensor of `kind` simulates without a `sim` table.
    pub fn default_for(kind: SensorKind) -> Self {
        SimSettings {
            scenario: SimScenario::Builtin(DEFAULT_SIM_SCENARIO),
            preset: Preset::default_for(sensor_channel(kind))
                .expect("every sensor kind has a preset"),
            seed: DEFAULT_SIM_SEED,
            device_errors: false,
            gravity_m_s2: shmfusion_estimators::gravity::default_gravity(),
        }
    }
}

/// The trajectory of a simulation.
#[derive(Debug, Clone, PartialEq)]
// One per simulated sensor, never in bulk: boxing the script's trajectory would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum SimScenario {
    Builtin(Scenario),
    /// A script file, read and checked with the configuration; `path` as resolved.
    Script {
        path: PathBuf,
        trajectory: Trajectory,
    },
}

impl SimScenario {
    /// The trajectory; `seed` draws a random built-in scenario's motion (the sensor's seed).
    pub fn trajectory(&self, seed: u64) -> Trajectory {
        match self {
            SimScenario::Builtin(scenario) => scenario.trajectory(seed),
            SimScenario::Script { trajectory, .. } => trajectory.clone(),
        }
    }

    /// The `scenario` value in the file.
    pub fn name(&self) -> String {
        match self {
            SimScenario::Builtin(scenario) => scenario.name().to_string(),
            SimScenario::Script { path, .. } => path.display().to_string(),
        }
    }
}

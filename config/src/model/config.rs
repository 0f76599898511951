//! The whole pipeline and its processes.

use std::path::PathBuf;

use super::estimator::EstimatorSettings;
use super::fusion::FusionSettings;
use super::polling::PollingSettings;
use super::role::Role;
use super::sensor::SensorSettings;
use super::site::Site;

/// The whole pipeline: one entry per process that `shmfusion up` starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Prefix of every iceoryx2 service name, so that pipelines with different prefixes never
    /// see each other.
    pub prefix: String,
    /// Where the logger writes its MCAP files.
    pub log_dir: PathBuf,
    /// In file order; names are unique.
    pub processes: Vec<Process>,
    /// The top-level `polling_program`, when the sensors follow one.
    pub polling: Option<PollingSettings>,
    /// Where the robot is: the local gravity of the simulator and every estimator.
    pub site: Site,
    /// The file this came from, or `<embedded default>`; repeated in every error.
    pub origin: String,
}

/// One process of the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Process {
    /// Unique within the configuration, so other processes can refer to it (a controller's
    /// `estimator`).
    pub name: String,
    /// What it does; the file's `kind` plus that kind's settings.
    pub role: Role,
}

impl Config {
    /// The process called `name`.
    pub fn process(&self, name: &str) -> Option<&Process> {
        self.processes.iter().find(|process| process.name == name)
    }

    /// Every estimator of every fusion process, with its process, in file order.
    pub fn estimators(
        &self,
    ) -> impl Iterator<Item = (&Process, &FusionSettings, &EstimatorSettings)> {
        self.processes
            .iter()
            .filter_map(|process| match &process.role {
                Role::Fusion(fusion) => Some((process, fusion)),
                _ => None,
            })
            .flat_map(|(process, fusion)| {
                fusion
                    .estimators
                    .iter()
                    .map(move |estimator| (process, fusion, estimator))
            })
    }

    /// The estimator called `name`, with its fusion process.
    pub fn estimator(&self, name: &str) -> Option<(&Process, &EstimatorSettings)> {
        self.estimators()
            .find(|(_, _, e)| e.name == name)
            .map(|(p, _, e)| (p, e))
    }

    /// Every sensor driver process with its settings, in file order.
    pub fn sensors(&self) -> impl Iterator<Item = (&Process, &SensorSettings)> {
        self.processes
            .iter()
            .filter_map(|process| match &process.role {
                Role::Sensor(sensor) => Some((process, sensor)),
                _ => None,
            })
    }
}

//! The controller client's settings.

use serde::Serialize;

/// Settings of the controller client.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSettings {
    /// Control loop rate, hertz: the rate of its commands with [`Trigger::Rate`], and of its
    /// stop commands while no fresh state comes with [`Trigger::State`].
    pub rate_hz: f64,
    /// Name of the estimator (a `[[process.estimator]]` of a fusion process) whose state the
    /// controller acts on.
    pub estimator: String,
    /// What makes it compute a command.
    pub trigger: Trigger,
}

/// What makes the controller compute a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Trigger {
    /// Every new state of its estimator, at once (woken by it, as the fusion daemon is woken by
    /// its sensors); a watchdog at `rate_hz` commands a stop while no fresh state comes.
    #[default]
    State,
    /// Its own fixed rate, acting on the newest state (a polling control loop).
    Rate,
}

impl Trigger {
    /// The `trigger` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Trigger::State => "state",
            Trigger::Rate => "rate",
        }
    }

    /// The inverse of [`Trigger::name`].
    pub fn from_name(name: &str) -> Option<Trigger> {
        [Trigger::State, Trigger::Rate]
            .into_iter()
            .find(|t| t.name() == name)
    }
}

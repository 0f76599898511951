//! The `[process.sim]` table of a sensor process with `source = "sim"`: which trajectory, which
//! simulated device, which seed, and whether the device's deterministic calibration errors are
//! applied.
//!
//! ```toml
//! [process.sim]
//! scenario = "tilt"       # static | tilt | straight | manoeuvre | vibration | handheld
//!                         # | handheld-bursts, or a script path
//! preset = "mpu6050"      # the device; the default is the kind's first preset
//! seed = 1                # same seed, same noise
//! device_errors = false   # apply the dissertation's calibration tables as device errors
//! ```
//!
//! A script path ends in `.toml` and is taken relative to the configuration file's directory;
//! the script is read and checked with the configuration, so a bad script stops `shmfusion up`
//! before anything starts.

use shmfusion_sim::{Preset, Scenario};

use crate::decode::fields::{Result, Section};
use crate::decode::script::load_script;
use crate::model::{SensorKind, SimScenario, SimSettings};

const SIM_KEYS: &[&str] = &["scenario", "preset", "seed", "device_errors"];

/// A simulated GNSS receiver's fix rate, Hz (§2.3 receivers: 1–10 Hz).
pub(crate) const GNSS_RATE_HZ: std::ops::RangeInclusive<f64> = 1.0..=10.0;

/// The simulator settings of a sensor of `kind`: from its `sim` table, or the defaults.
pub(crate) fn sim_settings(section: &Section<'_>, kind: SensorKind) -> Result<SimSettings> {
    let mut settings = SimSettings::default_for(kind);
    let Some(table) = section.table("sim")? else {
        return Ok(settings);
    };
    table.deny_unknown(SIM_KEYS, "the sim table")?;
    if let Some((field, name)) = table.string("scenario")? {
        settings.scenario = if name.ends_with(".toml") {
            let path = section.doc.resolve(name);
            let trajectory = load_script(&path).map_err(|err| {
                field.error(&section.doc, format!("bad trajectory script: {err}"))
            })?;
            SimScenario::Script { path, trajectory }
        } else {
            let scenario = Scenario::from_name(name).ok_or_else(|| {
                field.error(
                    &section.doc,
                    format!(
                        "unknown scenario `{name}` (expected {}, or a script path ending in .toml)",
                        Scenario::names().join(", ")
                    ),
                )
            })?;
            SimScenario::Builtin(scenario)
        };
    }
    if let Some((field, name)) = table.string("preset")? {
        let expected = Preset::names_for(crate::model::sensor_channel(kind));
        settings.preset = Preset::from_name(name)
            .filter(|p| expected.contains(&p.name()))
            .ok_or_else(|| {
                field.error(
                    &section.doc,
                    format!(
                        "unknown preset `{name}` for a process of kind {} (expected {})",
                        kind.name(),
                        expected.join(" or ")
                    ),
                )
            })?;
    }
    if let Some((field, seed)) = table.integer("seed")? {
        settings.seed = u64::try_from(seed)
            .map_err(|_| field.error(&section.doc, "seed must be a whole number ≥ 0"))?;
    }
    if let Some((_, device_errors)) = table.boolean("device_errors")? {
        settings.device_errors = device_errors;
    }
    Ok(settings)
}

//! The top-level `polling_program`: the sensors sample as `shmfusion plan-rates --json` planned.
//!
//! ```toml
//! polling_program = "plan.json"   # relative to this file's directory
//! ```
//!
//! Why top-level, not a key of the fusion process: a program schedules the sensor drivers,
//! which every consumer shares (one driver cannot follow two programs, so two fusion processes
//! with a program each would contradict each other), and a pipeline without a fusion process
//! (drivers and a logger) can still be polled by one. Every fusion process then runs its loop
//! in step with the cycle.
//!
//! How the program's sensors map to the configuration: each sensor name of the program is the
//! `name` of a sensor process (`plan-rates --rates imu=200,magnetometer=100,...`); one process
//! is one sensor, so an IMU's accelerometer and gyro are polled together. Refused, with the
//! error at this key:
//! * a name that is no process (the planner's default names `s1`, `s2`, ... included), or a
//!   process that is no sensor;
//! * a sensor whose source cannot be polled: `replay` publishes at the recording's times (or as
//!   fast as allowed), `serial` when the device sends a line; neither can be moved to a slot,
//!   so a program that counts on their slots would not describe what runs (plan without them);
//! * a program that polls a sensor less often than its `rate_hz` (longest interval above
//!   1/rate_hz, reported at that `rate_hz`): a plan made for other rates.
//!
//! A sensor process the program does not name keeps its own rate and schedule (a GNSS receiver
//! that sends its fixes at 5 Hz does not take a slot of a 400 Hz bus).
//!
//! A polled sensor's `rate_hz` becomes the program's mean rate, polls/cycle (≥ the rate as
//! written, which `Polled::written_rate_hz` keeps for writing the file back), and its driver
//! samples at its slot times within every cycle, cycles counted from the pipeline's epoch.

use shmfusion_analysis::rates::PollingProgram;

use crate::decode::fields::{Result, Section};
use crate::decode::process::Decoded;
use crate::decode::sim_source::GNSS_RATE_HZ;
use crate::model::{Polled, PollingSettings, Role, Source};

pub(crate) const KEY: &str = "polling_program";

/// Most ticks of a fusion loop in one polling cycle.
const MAX_TICKS_PER_CYCLE: f64 = 1e5;

/// Reads `polling_program` and applies it to the sensors in `decoded`.
pub(crate) fn decode<'a>(
    root: &Section<'a>,
    decoded: &mut [Decoded<'a>],
) -> Result<Option<PollingSettings>> {
    let Some((field, name)) = root.string(KEY)? else {
        return Ok(None);
    };
    if name.is_empty() {
        return Err(field.error(&root.doc, "must name a plan-rates JSON file"));
    }
    let path = root.doc.resolve(name);
    let program = PollingProgram::load(&path)
        .map_err(|e| field.error(&root.doc, format!("bad polling program: {e}")))?;
    // Kept absolute: the file a configuration is written back to (`to_toml`, e.g. `shmfusion
    // bench` hands its children one in another directory) must still find the program.
    let path = std::path::absolute(&path).unwrap_or(path);
    let settings = PollingSettings { path, program };
    let sensor_names: Vec<&str> = decoded
        .iter()
        .filter(|d| matches!(d.process.role, Role::Sensor(_)))
        .map(|d| d.process.name.as_str())
        .collect();
    let unknown = |sensor: &str, why: String| {
        field.error(
            &root.doc,
            format!(
                "the program polls `{sensor}`, {why} (sensor processes: {}); plan with their \
                 names: shmfusion plan-rates --rates {}",
                sensor_names.join(", "),
                sensor_names
                    .iter()
                    .map(|n| format!("{n}=RATE"))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        )
    };
    let program = &settings.program;
    let mut polled = Vec::new();
    for sensor in program.sensors() {
        let Some(index) = decoded.iter().position(|d| d.process.name == sensor) else {
            return Err(unknown(
                sensor,
                "which is no process of this configuration".into(),
            ));
        };
        let entry = &decoded[index];
        let Role::Sensor(sensor_settings) = &entry.process.role else {
            return Err(unknown(
                sensor,
                format!(
                    "a process of kind {}, not a sensor",
                    entry.process.role.kind_name()
                ),
            ));
        };
        if let Some(why) = unpollable(sensor_settings.source) {
            return Err(field.error(
                &root.doc,
                format!(
                    "the program polls `{sensor}`, whose source is {}: {why}, so it cannot \
                     take slots; plan without it (it keeps its own timing)",
                    sensor_settings.source.name()
                ),
            ));
        }
        let rate = sensor_settings.rate_hz;
        let gap_s = f64::from(program.largest_gap_slots(sensor)) / program.tick_hz;
        if gap_s > (1.0 + 1e-9) / rate {
            let rate_field = entry.rate_hz.as_ref().unwrap_or(&field);
            return Err(rate_field.error(
                &root.doc,
                format!(
                    "the polling program {} polls `{sensor}` at worst every {:.4} ms, longer \
                     than its period {:.4} ms: plan again with {sensor}={rate}",
                    settings.path.display(),
                    gap_s * 1e3,
                    1e3 / rate
                ),
            ));
        }
        let mean_rate = program.slots_of(sensor).len() as f64 / program.cycle_s();
        if !crate::limits::is_rate(mean_rate) {
            return Err(field.error(
                &root.doc,
                format!(
                    "the program polls `{sensor}` at {mean_rate} Hz on average: {}",
                    crate::limits::rate_rule()
                ),
            ));
        }
        let simulated_gnss = sensor_settings.source == Source::Sim
            && sensor_settings.kind == crate::model::SensorKind::Gnss;
        if simulated_gnss && !GNSS_RATE_HZ.contains(&mean_rate) {
            return Err(field.error(
                &root.doc,
                format!(
                    "the program polls the simulated GNSS receiver `{sensor}` at {mean_rate} Hz; \
                     it runs at 1 to 10 Hz"
                ),
            ));
        }
        polled.push((index, rate, mean_rate, settings.offsets_ns(sensor)));
    }
    // A fusion loop ticks a whole number of times per cycle, each tick an entry of its
    // schedule: a long cycle with a fast loop would be a schedule of millions.
    for entry in decoded.iter() {
        if let Role::Fusion(fusion) = &entry.process.role {
            let ticks = fusion.rate_hz * program.cycle_s();
            if ticks > MAX_TICKS_PER_CYCLE {
                return Err(field.error(
                    &root.doc,
                    format!(
                        "a cycle of {} s makes the {} Hz loop of `{}` tick {ticks:.0} times per \
                         cycle (at most {MAX_TICKS_PER_CYCLE:e}): plan a shorter cycle",
                        program.cycle_s(),
                        fusion.rate_hz,
                        entry.process.name
                    ),
                ));
            }
        }
    }
    for (index, written_rate_hz, mean_rate, offsets_ns) in polled {
        if let Role::Sensor(sensor) = &mut decoded[index].process.role {
            sensor.rate_hz = mean_rate;
            sensor.polled = Some(Polled {
                written_rate_hz,
                cycle_ns: settings.cycle_ns(),
                offsets_ns,
            });
        }
    }
    Ok(Some(settings))
}

/// Why a source cannot be polled by a program, if it cannot.
fn unpollable(source: Source) -> Option<&'static str> {
    match source {
        Source::Sim | Source::I2c => None,
        Source::Replay => Some("a replay publishes at the recording's own times"),
        Source::Serial => Some("a serial device sends each line when it chooses"),
    }
}

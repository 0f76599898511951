//! When the daemon's loop ticks: at its rate from start-up, or, with a polling program, in step
//! with the program's cycle.
//!
//! With a program the loop runs a whole number of ticks per cycle (or one every few cycles),
//! never fewer than `rate_hz` asks for ([`PollingSettings::loop_ticks`]), so every cycle sees
//! the same ticks at the same places among the slots: a tick takes the same sensors fresh each
//! time instead of drifting through the program. The ticks sit half a slot after cycle starts
//! (and their even divisions): a sample polled at a slot instant has half a slot to reach the
//! bus before a tick falls due, where a tick at the slot instant itself would race the driver
//! and take that sample one tick late, or not, by chance.

use shmfusion_config::{Config, FusionSettings};
use shmfusion_runtime::Schedule;

/// The loop's schedule for a daemon starting at `now_ns` on a pipeline whose epoch (the
/// start of cycle 0) is `epoch_ns`.
pub fn schedule(config: &Config, fusion: &FusionSettings, epoch_ns: u64, now_ns: u64) -> Schedule {
    let Some(polling) = &config.polling else {
        return Schedule::new(now_ns, fusion.rate_hz);
    };
    let (cycle_ns, offsets_ns) = polling.loop_ticks(fusion.rate_hz);
    let start =
        Schedule::cycle_start_after(epoch_ns, polling.cycle_ns(), now_ns) + polling.slot_ns() / 2;
    Schedule::phased(start, cycle_ns, offsets_ns)
}

/// The loop's mean rate, Hz.
pub fn rate_hz(schedule: &Schedule) -> f64 {
    1e9 / schedule.period_ns() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_config::Role;

    fn fusion(config: &Config) -> FusionSettings {
        config
            .processes
            .iter()
            .find_map(|p| match &p.role {
                Role::Fusion(f) => Some(f.clone()),
                _ => None,
            })
            .unwrap()
    }

    #[test]
    fn with_a_program_the_ticks_sit_between_the_slots_of_every_cycle() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/examples/polling-program.toml"
        );
        let config = Config::load(Some(std::path::Path::new(path))).unwrap();
        let settings = fusion(&config);
        let epoch = 5_000_000_000;
        let s = schedule(&config, &settings, epoch, epoch + 12_000_000);
        // 10 ms cycle of 2.5 ms slots; 200 Hz is two ticks a cycle, from the cycle at 20 ms.
        let ticks: Vec<u64> = (0..4).map(|k| s.deadline_of(k) - epoch).collect();
        assert_eq!(ticks, [21_250_000, 26_250_000, 31_250_000, 36_250_000]);
        assert_eq!(rate_hz(&s), 200.0);

        // Without one, the configured rate from now.
        let plain = Config::load(None).unwrap();
        let s = schedule(&plain, &fusion(&plain), epoch, epoch + 12_000_000);
        assert_eq!(s.deadline_of(0), epoch + 12_000_000);
        assert_eq!(s.period_ns(), 5_000_000);
    }
}

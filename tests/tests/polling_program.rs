//! `shmfusion up --config config/examples/polling-program.toml`: the sensors the polling
//! program names sample at its slots. From the log: each polled sensor's samples come at the
//! program's rate (the climate sensor at 100 Hz although 50 Hz were configured: the planner
//! gave it a slot every cycle) and at the program's phase within the 10 ms cycle, counted from
//! the pipeline's epoch (magnetometer 0, imu 2.5 and 7.5, climate 5 ms), so they are spread over
//! the cycle instead of all at once; the GNSS receiver, not in the program, keeps its 5 Hz.
//!
//! A sample's time is the driver's wake-up, at or after its slot; how late depends on the
//! machine, so the phase is checked as the median lateness being under half a slot (the sample
//! belongs to its own slot, not a neighbour's), and the figures are printed.

use std::path::Path;
use std::time::Duration;

use shmfusion_tests::running::Pipeline;

const CONFIG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../config/examples/polling-program.toml"
);
const PLAN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../config/examples/polling-plan.json"
);
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

#[test]
fn polled_sensors_sample_at_the_planned_rates_and_phases() {
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PLAN).unwrap()).unwrap();
    let slot_hz = plan["best"]["f_sum2_hz"].as_f64().unwrap();
    let slots = plan["program"].as_array().unwrap();
    let cycle_s = slots.len() as f64 / slot_hz;
    let slot_s = 1.0 / slot_hz;

    let pipeline = Pipeline::start_config("poll", Some(Path::new(CONFIG)));
    let epoch_ns = pipeline.epoch_ns();
    let done = pipeline.finish(Duration::from_secs(3));
    let log = done.log();

    let mut median_phases = Vec::new();
    for (sensor, planned_hz) in [("imu", 200.0), ("magnetometer", 100.0), ("climate", 100.0)] {
        let offsets: Vec<f64> = slots
            .iter()
            .filter(|s| s["sensor"] == sensor)
            .map(|s| s["time_s"].as_f64().unwrap())
            .collect();
        assert_eq!(
            offsets.len() as f64,
            (planned_hz * cycle_s).round(),
            "{sensor}: polls per cycle"
        );
        let times: Vec<u64> = log.topics[&format!("/{sensor}/{sensor}")]
            .iter()
            .map(|m| m.json["header"]["sample_ns"].as_u64().unwrap())
            .collect();
        assert!(times.len() > 100, "{sensor}: {} samples", times.len());
        // Rate over the samples' own span.
        let span_s = (times[times.len() - 1] - times[0]) as f64 * 1e-9;
        let rate = (times.len() - 1) as f64 / span_s;
        // Phase: lateness after the nearest slot of this sensor at or before the sample.
        let mut lateness = Vec::new();
        let mut per_slot = vec![0usize; offsets.len()];
        let mut phases = Vec::new();
        for &t in &times {
            let phase = ((t - epoch_ns) as f64 * 1e-9).rem_euclid(cycle_s);
            phases.push(phase);
            let (slot, late) = offsets
                .iter()
                .map(|o| (phase - o).rem_euclid(cycle_s))
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            per_slot[slot] += 1;
            lateness.push(late);
        }
        let median_late = median(&mut lateness);
        let p90 = lateness[lateness.len() * 9 / 10];
        eprintln!(
            "{sensor}: {} samples, {rate:.2} Hz (planned {planned_hz}), slots {offsets:?} s, \
             lateness median {:.3} ms, p90 {:.3} ms, per slot {per_slot:?}",
            times.len(),
            median_late * 1e3,
            p90 * 1e3
        );
        assert!(
            (rate - planned_hz).abs() <= 0.05 * planned_hz,
            "{sensor}: {rate} Hz, planned {planned_hz}"
        );
        assert!(
            median_late < slot_s / 2.0,
            "{sensor}: median {median_late} s after its slot, half a slot is {}",
            slot_s / 2.0
        );
        // Each of its slots gets its share (the imu's two alternate).
        for (slot, n) in per_slot.iter().enumerate() {
            assert!(
                *n as f64 >= 0.4 * times.len() as f64 / offsets.len() as f64,
                "{sensor}: slot {slot} has {n} of {} samples",
                times.len()
            );
        }
        median_phases.push((sensor, median(&mut phases)));
    }
    // Spread, not at once: the single-slot sensors half a cycle apart, as planned.
    let phase = |name: &str| median_phases.iter().find(|(s, _)| *s == name).unwrap().1;
    let apart = phase("climate") - phase("magnetometer");
    assert!(
        (apart - 2.0 * slot_s).abs() < slot_s / 2.0,
        "climate {} s after the magnetometer, planned {}",
        apart,
        2.0 * slot_s
    );

    // Not in the program: the GNSS keeps its own rate.
    let gnss = &log.topics["/gnss/gnss"];
    let first = gnss[0].json["header"]["sample_ns"].as_u64().unwrap();
    let last = gnss[gnss.len() - 1].json["header"]["sample_ns"]
        .as_u64()
        .unwrap();
    let gnss_hz = (gnss.len() - 1) as f64 / ((last - first) as f64 * 1e-9);
    assert!((gnss_hz - 5.0).abs() < 0.5, "gnss at {gnss_hz} Hz");

    // The fusion loop followed the cycle: 200 Hz is two ticks of each 10 ms cycle.
    let stem = done.mcap.file_stem().unwrap().to_string_lossy().to_string();
    let out =
        std::fs::read_to_string(done.mcap.with_file_name(format!("{stem}.fusion.out"))).unwrap();
    let fusion: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(fusion["rate_hz"], 200.0, "{fusion}");

    for p in done.summary["processes"].as_array().unwrap() {
        assert_eq!(p["exit"], "exit 0", "{p}");
        assert_eq!(p["restarts"], 0, "{p}");
    }
}

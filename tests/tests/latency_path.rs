//! The sample-to-command path: `up` starts the readers before their publishers, each after it
//! reported ready, so nothing is queued or lost at the start; and a fusion daemon that was
//! stopped resumes with fresh states instead of a burst of late ones.

use shm_types::{HealthState, STATUS_DIVERGED_RESET};
use shmfusion_tests::running::Pipeline;

const MS: u64 = 1_000_000;

/// Kinds of the processes that read what drivers publish.
const READERS: [&str; 4] = ["logger", "health", "fusion", "controller"];

#[test]
fn drivers_start_after_every_reader_is_ready_and_their_first_samples_arrive() {
    let pipeline = Pipeline::start("ready");
    let done = pipeline.finish(std::time::Duration::from_millis(500));
    assert!(done.output.status.success(), "{}", done.stderr);

    let processes = done.summary["processes"].as_array().unwrap();
    let first_run = |p: &serde_json::Value, key: &str| p["runs"][0][key].as_u64();
    let readers_ready = processes
        .iter()
        .filter(|p| READERS.contains(&p["kind"].as_str().unwrap()))
        .map(|p| {
            first_run(p, "ready_ns").unwrap_or_else(|| panic!("{} never ready: {p}", p["name"]))
        })
        .max()
        .unwrap();
    let drivers: Vec<_> = processes
        .iter()
        .filter(|p| !READERS.contains(&p["kind"].as_str().unwrap()))
        .collect();
    // Every sensor driver of the default configuration.
    let sensors = shmfusion_config::Config::load(None)
        .unwrap()
        .sensors()
        .count();
    assert_eq!(drivers.len(), sensors, "{}", done.summary);
    for driver in drivers {
        let started = first_run(driver, "started_ns").unwrap();
        assert!(
            started >= readers_ready,
            "{} started {:.1} ms before the last reader was ready",
            driver["name"],
            (readers_ready - started) as f64 / 1e6
        );
    }

    // The daemon read every sensor from its first sample on, without a gap; so did the logger.
    let received = &done.process("fusion")["report"]["received_inputs"];
    for sensor in ["imu", "magnetometer", "climate", "ultrasonic", "gnss"] {
        assert_eq!(
            received[sensor]["first_seq"], 0,
            "fusion missed the start of {sensor}: {received}"
        );
        assert_eq!(received[sensor]["gaps"], 0, "{sensor}: {received}");
    }
    let log = done.log();
    let imu = &log.topics["/imu/imu"];
    assert_eq!(
        imu[0].json["header"]["seq"], 0,
        "the logger missed the start"
    );
    // The first state holds the IMU's first samples: the daemon's loop was running when they
    // came, so its first estimate follows the first sample by a tick, not by a start-up.
    let first_state = &log.topics["/fused/complementary"][0];
    let first_imu_ns = imu[0].log_time;
    assert!(
        first_state.log_time <= first_imu_ns + 50 * MS,
        "first state {:.1} ms after the first IMU sample",
        (first_state.log_time as f64 - first_imu_ns as f64) / 1e6
    );
}

#[test]
fn a_stopped_fusion_daemon_resumes_with_fresh_states_not_a_burst() {
    let pipeline = Pipeline::start("resume");
    std::thread::sleep(std::time::Duration::from_millis(500));
    let stop = pipeline.chaos(&["stop", "fusion", "--duration", "3"]);
    let done = pipeline.finish(std::time::Duration::from_secs(2));
    assert!(done.output.status.success(), "{}", done.stderr);
    let (at, end) = (
        stop["at_ns"].as_u64().unwrap(),
        stop["end_ns"].as_u64().unwrap(),
    );
    let log = done.log();

    let report = &done.process("fusion")["report"];
    for estimator in report["estimators"].as_array().unwrap() {
        let name = estimator["estimator"].as_str().unwrap();
        let states = &log.topics[&format!("/fused/{name}")];
        // Published more than 100 ms after the instant they describe: at most the one
        // state of the tick the daemon resumed at.
        let late: Vec<f64> = states
            .iter()
            .filter(|m| m.publish_time > m.log_time + 100 * MS)
            .map(|m| (m.publish_time - m.log_time) as f64 / 1e6)
            .collect();
        eprintln!(
            "{name}: {} states, {} published late (ms): {late:?}; skipped ticks {}",
            states.len(),
            late.len(),
            estimator["skipped_ticks"]
        );
        assert!(late.len() <= 1, "{name}: {late:?}");
        assert!(
            estimator["skipped_ticks"].as_u64().unwrap() > 0,
            "{name}: the stall's ticks were not counted as skipped: {estimator}"
        );
        // A stall is no divergence: no reset, and no state says so.
        assert_eq!(estimator["resets"], 0, "{name}: {estimator}");
        assert!(
            states
                .iter()
                .all(|m| m.json["status"].as_u64().unwrap() & STATUS_DIVERGED_RESET as u64 == 0),
            "{name}: a state after the stall says the estimator was reset"
        );
        // And it published again soon after it was resumed.
        assert!(
            states
                .iter()
                .any(|m| m.publish_time > end && m.publish_time < end + 500 * MS),
            "{name}: nothing within 500 ms of the resume"
        );
    }

    // Nothing was called a flood: not the fused channels that resumed, nor anything else.
    for m in &log.topics["/health/health"] {
        for entry in m.json["entries"].as_array().unwrap() {
            assert_ne!(
                entry["state"],
                HealthState::Flood.name(),
                "{} called FLOOD {:.0} ms after the stop began",
                entry["publisher"],
                (m.publish_time as f64 - at as f64) / 1e6
            );
        }
    }
}

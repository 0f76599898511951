//! `shmfusion up` as a supervisor: one pipeline per prefix however two are started, every crash
//! reported (by the health monitor even when the restart beats the node listing, and in the
//! summary with every exit), and a child that keeps crashing stops the pipeline with its name
//! and its last lines instead of being restarted forever.

use std::time::{Duration, Instant};

use shm_types::HealthState;
use shmfusion_tests::running::{health_of, Pipeline};
use shmfusion_tests::{leftovers, unique_prefix, Started};

#[test]
fn of_two_ups_started_at_once_on_one_prefix_exactly_one_runs() {
    let prefix = unique_prefix("twin");
    let dir = tempfile::tempdir().unwrap();
    let start = |n: &str| {
        let log_dir = dir.path().join(n);
        Started::spawn(
            "shmfusion",
            &[
                "up",
                "--duration",
                "2",
                "--prefix",
                &prefix,
                "--log-dir",
                log_dir.to_str().unwrap(),
            ],
        )
    };
    let (a, b) = (start("a"), start("b"));
    let (a, b) = (a.wait(), b.wait());
    let codes = [a.status.code(), b.status.code()];
    assert!(
        codes.contains(&Some(0)) && codes.contains(&Some(2)),
        "expected one run (0) and one refusal (2): {codes:?}\n{}\n{}",
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr)
    );
    let refused = if a.status.code() == Some(2) { &a } else { &b };
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains(&format!("prefix `{prefix}` is in use")) && stderr.contains("pid "),
        "{stderr}"
    );
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn a_driver_killed_and_restarted_faster_than_the_listing_is_reported_dead_then_ok() {
    // The GNSS driver publishes at 5 Hz: health lists the nodes only after two of its periods
    // (400 ms) of silence, and `up` restarts it within about 220 ms.
    let pipeline = Pipeline::start("gnsskill");
    std::thread::sleep(Duration::from_millis(500));
    let kill = pipeline.chaos(&["kill", "gnss"]);
    let at = kill["at_ns"].as_u64().unwrap();
    let done = pipeline.finish(Duration::from_millis(1_500));
    assert!(done.output.status.success(), "{}", done.stderr);
    done.assert_only_restarted("gnss");
    let log = done.log();
    let states: Vec<(i64, u32)> = health_of(&log, "/gnss/gnss")
        .iter()
        .filter(|h| h.published_ns >= at)
        .map(|h| ((h.published_ns as i64 - at as i64) / 1_000_000, h.state))
        .collect();
    let dead = states
        .iter()
        .position(|&(_, s)| s == HealthState::Dead as u32)
        .unwrap_or_else(|| panic!("never DEAD after the kill: {states:?}"));
    assert!(
        states[dead..]
            .iter()
            .any(|&(_, s)| s == HealthState::Ok as u32),
        "never OK after the restart: {states:?}"
    );
    // The summary keeps both runs: the one that was killed, and the one that stopped cleanly.
    let runs = done.process("gnss")["runs"].as_array().unwrap().clone();
    let exits: Vec<_> = runs.iter().map(|r| r["exit"].as_str().unwrap()).collect();
    assert_eq!(exits, ["signal 9", "exit 0"], "{runs:?}");
    assert!(runs
        .iter()
        .all(|r| r["ended_ns"].as_u64() > r["started_ns"].as_u64()));
}

#[test]
fn a_child_that_keeps_crashing_stops_the_pipeline_naming_it() {
    let pipeline = Pipeline::start_with(
        "crashloop",
        None,
        &["--restart-limit", "2", "--restart-window", "60"],
    );
    // Three crashes in a row (each restart waited for): one more than the limit allows.
    for _ in 0..3 {
        let pid = pipeline.pid_of("ultrasonic");
        pipeline.chaos(&["kill", "ultrasonic"]);
        let deadline = Instant::now() + Duration::from_secs(15);
        while Instant::now() < deadline {
            let restarted = pipeline.find_pid_of("ultrasonic").is_some_and(|p| p != pid);
            if restarted {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let prefix = pipeline.prefix.clone();
    let (output, dir) = pipeline.wait_exit();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("`ultrasonic` exited 3 times within 60s") && stderr.contains("giving up"),
        "{stderr}"
    );
    // Its last lines are quoted, marked with its name.
    assert!(stderr.contains("  [ultrasonic] "), "{stderr}");
    // The summary was written and keeps every run.
    let summary = std::fs::read_dir(dir.path().join("logs"))
        .unwrap()
        .flatten()
        .find(|e| e.file_name().to_string_lossy().ends_with(".summary.json"))
        .expect("no summary");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary.path()).unwrap()).unwrap();
    let ultrasonic = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "ultrasonic")
        .unwrap();
    let runs = ultrasonic["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3, "{ultrasonic}");
    assert!(runs.iter().all(|r| r["exit"] == "signal 9"), "{ultrasonic}");
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn drivers_killed_while_they_start_leave_nothing_that_stops_the_next_run() {
    // Alone on its prefix, the driver creates its node and its service; killed part-way
    // through (0 to 60 ms after its start), it leaves files no iceoryx2 listing shows, or a
    // service that "hangs in creation", which every later process that opens it fails on.
    let prefix = unique_prefix("killstart");
    let dir = tempfile::tempdir().unwrap();
    let log_dir = dir.path().to_str().unwrap();
    for i in 0..40 {
        let driver = Started::spawn(
            "shmfusion-ultrasonic",
            &[
                "--name",
                "ultrasonic",
                "--prefix",
                &prefix,
                "--log-dir",
                log_dir,
            ],
        );
        std::thread::sleep(Duration::from_micros(i * 1_500));
        drop(driver); // SIGKILL, by pid
    }
    let left_by_kills = leftovers(&prefix).len();
    let up = shmfusion_tests::run(
        "shmfusion",
        &[
            "up",
            "--duration",
            "1",
            "--prefix",
            &prefix,
            "--log-dir",
            log_dir,
        ],
    );
    assert!(
        up.status.success(),
        "after the kills ({left_by_kills} files left):\n{}",
        String::from_utf8_lossy(&up.stderr)
    );
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

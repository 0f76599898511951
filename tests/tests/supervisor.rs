//! `shmfusion up` restarts a killed child with backoff, and the pipeline still ends clean.

use std::time::{Duration, Instant};

use shmfusion_tests::{children_named, leftovers, read_log, unique_prefix, Started};

#[test]
fn a_killed_driver_is_restarted_and_the_log_goes_on() {
    let prefix = unique_prefix("sup");
    let dir = tempfile::tempdir().unwrap();
    let log_dir = dir.path().join("logs");
    let up = Started::spawn(
        "shmfusion",
        &[
            "up",
            "--duration",
            "4",
            "--prefix",
            &prefix,
            "--log-dir",
            log_dir.to_str().unwrap(),
        ],
    );
    let up_pid = up.0.as_ref().unwrap().id();
    // Wait for the IMU driver, let it run a moment, then kill it as a crash would.
    let deadline = Instant::now() + Duration::from_secs(20);
    let imu = loop {
        if let Some(&pid) = children_named(up_pid, "shmfusion-imu").first() {
            break pid;
        }
        assert!(Instant::now() < deadline, "the IMU driver never started");
        std::thread::sleep(Duration::from_millis(20));
    };
    // The simulated IMU creates two services (its samples and the truth) before its first
    // sample, about half a second on a loaded machine: give it time to publish some.
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: kill on the pid of a process this test's `up` started.
    assert_eq!(unsafe { libc::kill(imu as libc::pid_t, libc::SIGKILL) }, 0);

    let out = up.wait();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("restarting"),
        "the restart was not logged: {stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mcap = stdout
        .lines()
        .find(|l| l.ends_with(".mcap"))
        .expect("MCAP path");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(mcap.replace(".mcap", ".summary.json")).unwrap(),
    )
    .unwrap();
    let imu_entry = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "imu")
        .unwrap();
    assert_eq!(imu_entry["restarts"], 1, "{summary}");
    assert_eq!(
        imu_entry["exit"], "exit 0",
        "the restarted driver stops cleanly"
    );

    // The restarted driver publishes again from sequence 0, and the log has both runs.
    let log = read_log(std::path::Path::new(mcap)).unwrap();
    let imu_msgs = &log.topics["/imu/imu"];
    let restarts = imu_msgs
        .windows(2)
        .filter(|w| w[1].sequence < w[0].sequence)
        .count();
    assert_eq!(
        restarts, 1,
        "expected one restart from sequence 0 in the log"
    );
    assert!(
        leftovers(&prefix).is_empty(),
        "left behind: {:?}",
        leftovers(&prefix)
    );
}

//! `shmfusion chaos` refuses clearly when there is nothing to act on.

use shmfusion_tests::{run, unique_prefix};

#[test]
fn chaos_without_a_running_pipeline_names_the_prefix_and_the_state_file() {
    let prefix = unique_prefix("nochaos");
    let out = run("shmfusion", &["chaos", "kill", "imu", "--prefix", &prefix]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no running `shmfusion up`"), "{stderr}");
    assert!(stderr.contains(&format!("{prefix}.json")), "{stderr}");

    let out = run("shmfusion", &["chaos", "flood", "imu", "--rate", "-5"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--rate -5: rate must be a positive number of hertz, from 0.001"),
        "{stderr}"
    );

    let out = run("shmfusion", &["chaos", "explode", "imu"]);
    assert_eq!(out.status.code(), Some(2));
}

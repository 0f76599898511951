//! A process built from another payload layout is refused with a clear error, whichever of the
//! two joins first.

use shm_types::{SensorKind, LAYOUT_VERSION};
use shmfusion_tests::{leftovers, run, unique_prefix, Started};

/// Waits for the first shared-memory file of `prefix` (the layout-v999 process creates one
/// service only).
fn wait_for_first_file(prefix: &str) {
    for _ in 0..400 {
        if !leftovers(prefix).is_empty() {
            // Give the port a moment past the first file.
            std::thread::sleep(std::time::Duration::from_millis(200));
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the first process never created its service");
}

#[test]
fn a_newer_layout_is_refused_by_a_running_driver_s_service() {
    let prefix = unique_prefix("lay1");
    let driver = Started::spawn(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "20"],
    );
    // The driver creates its truth service before its IMU service: wait for that one.
    assert!(
        shmfusion_tests::sources::wait_for_service(
            &prefix,
            shm_types::Channel::Sensor(SensorKind::Imu),
            "imu",
            std::time::Duration::from_secs(20)
        ),
        "the driver never created its service"
    );
    let out = run("shmfusion-test-layout-v999", &[&prefix, "subscribe", "imu"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains(&format!("{prefix}/v{LAYOUT_VERSION}/imu/imu")),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("layout v{LAYOUT_VERSION}")) && stderr.contains("layout v999"),
        "{stderr}"
    );
    let driver_out = driver.stop();
    assert!(driver_out.status.success());
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn a_driver_refuses_a_service_of_another_layout() {
    let prefix = unique_prefix("lay2");
    let other = Started::spawn(
        "shmfusion-test-layout-v999",
        &[&prefix, "publish", "imu", "20"],
    );
    wait_for_first_file(&prefix);
    let out = run(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "5"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains(&format!("{prefix}/v999/imu/imu")),
        "{stderr}"
    );
    assert!(
        stderr.contains("rebuild every shmfusion process"),
        "{stderr}"
    );
    other.stop();
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

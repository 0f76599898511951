//! `shmfusion up` restarts a killed child with backoff, and the pipeline still ends clean.

use std::time::Duration;

use shmfusion_tests::running::Pipeline;

#[test]
fn a_killed_driver_is_restarted_and_the_log_goes_on() {
    // The pipeline is first waited for until it is healthy: `up` starts a child once the
    // previous one has joined the bus, not once it has subscribed to everything, and on a
    // loaded machine the logger may subscribe only after the IMU driver has started.
    let pipeline = Pipeline::start("sup");
    std::thread::sleep(Duration::from_millis(700));
    let imu = pipeline.pid_of("imu");
    // SAFETY: kill on the pid of a process this test's `up` started.
    assert_eq!(unsafe { libc::kill(imu as libc::pid_t, libc::SIGKILL) }, 0);
    let done = pipeline.finish(Duration::from_millis(2_500));

    assert!(done.output.status.success(), "{}", done.stderr);
    assert!(
        done.stderr.contains("restarting"),
        "the restart was not logged: {}",
        done.stderr
    );
    let imu_entry = done.process("imu");
    assert_eq!(imu_entry["restarts"], 1, "{}", done.summary);
    assert_eq!(
        imu_entry["exit"], "exit 0",
        "the restarted driver stops cleanly"
    );

    // The restarted driver publishes again from sequence 0, and the log has both runs.
    let log = done.log();
    let imu_msgs = &log.topics["/imu/imu"];
    let restarts = imu_msgs
        .windows(2)
        .filter(|w| w[1].sequence < w[0].sequence)
        .count();
    assert_eq!(
        restarts, 1,
        "expected one restart from sequence 0 in the log"
    );
    // (`finish` checked that nothing was left in shared memory.)
}

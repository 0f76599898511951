//! `shmfusion chaos kill imu`: the health monitor publishes DEAD within max(3 periods, 50 ms)
//! of the kill, `up` restarts only the driver, the fusion daemon flags the IMU stale meanwhile,
//! keeps publishing, and uses the IMU again within 100 ms of its first new sample.

use shm_types::{sensor_status, HealthState, SensorKind};
use shmfusion_tests::running::{all_finite, first_in_state, longest_gap, Pipeline};

const MS: u64 = 1_000_000;
/// The health monitor's detection period (clients/health DETECTION_PERIOD_NS): the slack
/// allowed on top of the bound, because the monitor looks at the node list that often.
const HEALTH_WAKE_NS: u64 = 10 * MS;

#[test]
fn a_killed_driver_is_dead_within_the_bound_then_restarted_and_used_again() {
    let pipeline = Pipeline::start("kill");
    std::thread::sleep(std::time::Duration::from_millis(800));
    let kill = pipeline.chaos(&["kill", "imu"]);
    let killed_ns = kill["at_ns"].as_u64().unwrap();
    let done = pipeline.finish(std::time::Duration::from_secs_f64(2.5));
    assert!(done.output.status.success(), "{}", done.stderr);

    // Only the IMU driver was restarted.
    done.assert_only_restarted("imu");
    let log = done.log();

    // DEAD, published (as a transition report) within max(3 × 5 ms, 50 ms) + one wake.
    let dead = first_in_state(&log, "/imu/imu", HealthState::Dead, killed_ns)
        .expect("no DEAD report after the kill");
    assert!(
        dead.transition_report,
        "DEAD came only with a periodic report"
    );
    let detection_ns = dead.published_ns - killed_ns;
    eprintln!(
        "kill -> DEAD published: {:.1} ms (seen at {:.1} ms)",
        detection_ns as f64 / 1e6,
        (dead.changed_ns - killed_ns) as f64 / 1e6
    );
    assert!(
        detection_ns <= 50 * MS + HEALTH_WAKE_NS,
        "DEAD published {:.1} ms after the kill",
        detection_ns as f64 / 1e6
    );

    // The restarted driver publishes again (its sequence starts over), and the monitor says
    // OK. Every sample timed after the kill is the new driver's.
    let imu = &log.topics["/imu/imu"];
    let back = imu
        .iter()
        .find(|m| m.log_time > killed_ns)
        .expect("no sample of the restarted driver");
    assert!(
        imu.windows(2).any(|w| w[1].sequence < w[0].sequence),
        "no sequence restart"
    );
    let ok = first_in_state(&log, "/imu/imu", HealthState::Ok, back.log_time)
        .expect("the IMU never came back OK");
    eprintln!(
        "kill -> first new IMU sample: {:.0} ms; -> OK published: {:.0} ms",
        (back.log_time - killed_ns) as f64 / 1e6,
        (ok.published_ns - killed_ns) as f64 / 1e6
    );
    // (No bound in the issue; loose, since the monitor may be busy removing the dead node's
    // resources on a loaded machine.)
    assert!(ok.published_ns - back.log_time <= 300 * MS);

    // The fused stream went on through the outage, with the IMU flagged stale, and never NaN.
    let fused = &log.topics["/fused/complementary"];
    assert!(
        fused.iter().all(|m| all_finite(&m.json)),
        "a fused state held NaN"
    );
    let (gap, at) = longest_gap(fused);
    eprintln!("longest fused gap: {:.1} ms", gap as f64 / 1e6);
    // Loose (a loaded machine delays processes), but far below the outage.
    assert!(
        gap <= 250 * MS,
        "fused stream silent for {:.1} ms at {at}",
        gap as f64 / 1e6
    );
    let stale = sensor_status::bit(SensorKind::Imu, sensor_status::STALE) as u64;
    let used = sensor_status::bit(SensorKind::Imu, sensor_status::USED) as u64;
    let status = |m: &shmfusion_tests::Logged| m.json["status"].as_u64().unwrap();
    let unflagged: Vec<_> = fused
        .iter()
        .filter(|m| m.log_time > killed_ns + 60 * MS && m.log_time + 10 * MS < back.log_time)
        .filter(|m| status(m) & stale == 0)
        .map(|m| ((m.log_time - killed_ns) / MS, status(m)))
        .collect();
    assert!(
        unflagged.is_empty(),
        "fused states during the outage without the IMU stale bit (ms after the kill, status): \
         {unflagged:?}; the new driver's first sample at {} ms",
        (back.log_time - killed_ns) / MS
    );
    let reused = fused
        .iter()
        .find(|m| m.log_time >= back.log_time && status(m) & used != 0 && status(m) & stale == 0)
        .expect("the IMU was never used again");
    eprintln!(
        "IMU used again {:.1} ms after its first new sample",
        (reused.log_time - back.log_time) as f64 / 1e6
    );
    assert!(reused.log_time - back.log_time <= 100 * MS);
}

//! `shmfusion chaos stop` (SIGSTOP/SIGCONT) and `stall` (alive, not publishing): the health
//! monitor calls the publisher STALE, never DEAD, and OK again when it resumes; the fusion daemon
//! flags the stalled IMU and uses it again within 100 ms of its first new sample.

use shm_types::{sensor_status, HealthState, SensorKind};
use shmfusion_tests::running::{all_finite, first_in_state, health_of, longest_gap, Pipeline};

const MS: u64 = 1_000_000;

#[test]
fn stopped_and_stalled_publishers_are_stale_and_recover() {
    let pipeline = Pipeline::start("stop");
    std::thread::sleep(std::time::Duration::from_millis(600));
    let stop = pipeline.chaos(&["stop", "magnetometer", "--duration", "0.5"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let stall = pipeline.chaos(&["stall", "imu", "--duration", "0.5"]);
    let done = pipeline.finish(std::time::Duration::from_secs_f64(1.0));
    assert!(done.output.status.success(), "{}", done.stderr);
    for (name, restarts) in done.restarts() {
        assert_eq!(restarts, 0, "{name} was restarted: {}", done.summary);
    }
    let log = done.log();

    for (publisher, fault, stale_after_ns) in [
        ("/magnetometer/magnetometer", &stop, 60 * MS),
        ("/imu/imu", &stall, 50 * MS),
    ] {
        let (at, end) = (
            fault["at_ns"].as_u64().unwrap(),
            fault["end_ns"].as_u64().unwrap(),
        );
        let seen = health_of(&log, publisher);
        let history: Vec<_> = seen
            .iter()
            .map(|h| ((h.published_ns as i64 - at as i64) / MS as i64, h.state))
            .collect();
        eprintln!("{publisher} (ms after the fault, state): {history:?}");
        // The machine may have made it look stale just before the fault; then it stays so.
        let state_at = |t: u64| {
            seen.iter()
                .take_while(|h| h.published_ns <= t)
                .last()
                .map(|h| h.state)
        };
        let stale = seen
            .iter()
            .find(|h| h.state == HealthState::Stale as u32 && h.published_ns >= at)
            .map_or(0, |h| h.published_ns - at);
        eprintln!(
            "{publisher}: STALE published {:.1} ms after the fault (stale deadline {} ms)",
            stale as f64 / 1e6,
            stale_after_ns / MS
        );
        // The deadline plus one health wake (10 ms), plus slack for a loaded machine (the
        // issue sets no bound for STALE; shared 2-core machines delay processes by 100 ms).
        let by = at + stale_after_ns + 10 * MS + 200 * MS;
        assert_eq!(
            state_at(by),
            Some(HealthState::Stale as u32),
            "{publisher}: not STALE {} ms after the fault: {history:?}",
            (by - at) / MS
        );
        assert!(
            seen.iter()
                .filter(|h| h.published_ns >= at && h.published_ns <= end)
                .all(|h| h.state != HealthState::Dead as u32),
            "{publisher}: called DEAD while alive: {history:?}"
        );
        let ok = first_in_state(&log, publisher, HealthState::Ok, end)
            .unwrap_or_else(|| panic!("{publisher}: never OK again: {history:?}"));
        eprintln!(
            "{publisher}: OK published {:.1} ms after the resume",
            (ok.published_ns - end) as f64 / 1e6
        );
        assert!(ok.published_ns - end <= 400 * MS, "{history:?}");
    }

    // The fused stream: never NaN, no long gap, the IMU flagged while stalled and used again
    // within 100 ms of its first new sample.
    let fused = &log.topics["/fused/complementary"];
    assert!(fused.iter().all(|m| all_finite(&m.json)));
    let (gap, _) = longest_gap(fused);
    eprintln!("longest fused gap: {:.1} ms", gap as f64 / 1e6);
    assert!(gap <= 250 * MS);
    let (at, end) = (
        stall["at_ns"].as_u64().unwrap(),
        stall["end_ns"].as_u64().unwrap(),
    );
    let stale_bit = sensor_status::bit(SensorKind::Imu, sensor_status::STALE) as u64;
    let status = |m: &shmfusion_tests::Logged| m.json["status"].as_u64().unwrap();
    let unflagged: Vec<_> = fused
        .iter()
        // (A tick just before the resume is judged when it runs, a little later: by then the
        // first new sample may have come, and the state says so.)
        .filter(|m| m.log_time > at + 70 * MS && m.log_time + 10 * MS < end)
        .filter(|m| status(m) & stale_bit == 0)
        .map(|m| ((m.log_time - at) / MS, status(m)))
        .collect();
    assert!(unflagged.is_empty(), "states during the stall without the IMU stale bit (ms after the stall, status): {unflagged:?}");
    let back = log.topics["/imu/imu"]
        .iter()
        .find(|m| m.log_time > end)
        .expect("the IMU never published again")
        .log_time;
    let reused = fused
        .iter()
        .find(|m| m.log_time >= back && status(m) & stale_bit == 0)
        .expect("the IMU never used again");
    eprintln!(
        "IMU used again {:.1} ms after its first new sample",
        (reused.log_time - back) as f64 / 1e6
    );
    assert!(reused.log_time - back <= 100 * MS);
    // The stalled driver skipped its samples: its log shows a gap, not a burst afterwards.
    let imu = &log.topics["/imu/imu"];
    let (imu_gap, _) = longest_gap(imu);
    assert!(imu_gap >= 400 * MS, "the IMU never stalled ({imu_gap} ns)");
}

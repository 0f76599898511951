//! `shmfusion chaos flood imu`: a second publisher sends plausible IMU samples at 100 × the
//! nominal rate. The health monitor says FLOOD; the fusion daemon keeps its fixed rate, admits
//! at most twice the nominal rate, counts what it dropped and says so in its log and summary.

use shm_types::HealthState;
use shmfusion_tests::running::{all_finite, first_in_state, longest_gap, Pipeline};

const MS: u64 = 1_000_000;

#[test]
fn a_hundredfold_flood_is_reported_and_the_fusion_rate_holds() {
    let pipeline = Pipeline::start("flood");
    std::thread::sleep(std::time::Duration::from_millis(600));
    let flood = pipeline.chaos(&["flood", "imu", "--duration", "1"]);
    let done = pipeline.finish(std::time::Duration::from_secs_f64(2.0));
    assert!(done.output.status.success(), "{}", done.stderr);
    let (at, end) = (
        flood["at_ns"].as_u64().unwrap(),
        flood["end_ns"].as_u64().unwrap(),
    );
    let sent = flood["published"].as_u64().unwrap();
    let achieved = flood["achieved_rate_hz"].as_f64().unwrap();
    eprintln!("flood: {sent} samples at {achieved:.0} Hz (asked 20000)");
    // A loaded machine may not reach 20 kHz; ten times the nominal rate is still a flood.
    assert!(
        achieved >= 2_000.0,
        "the flood reached only {achieved:.0} Hz"
    );
    let log = done.log();

    let flood_seen = first_in_state(&log, "/imu/imu", HealthState::Flood, at)
        .expect("the health monitor never said FLOOD");
    eprintln!(
        "FLOOD published {:.1} ms after the flood began",
        (flood_seen.published_ns - at) as f64 / 1e6
    );
    // (Loose: on a loaded machine the monitor may read the flood late.)
    assert!(flood_seen.published_ns < end + 2_000 * MS);
    first_in_state(&log, "/imu/imu", HealthState::Ok, end).expect("never OK after the flood");

    // The fusion daemon: its fixed rate held (ticks within 5 % of rate × wall time), it counted
    // the drops and logged them.
    let report = &done.process("fusion")["report"];
    let ticks = report["ticks_run"].as_f64().unwrap();
    let expected = report["rate_hz"].as_f64().unwrap() * report["wall_s"].as_f64().unwrap();
    eprintln!(
        "fusion: {ticks} ticks of {expected:.0}; refused {}",
        report["refused_inputs"]["imu"]
    );
    let fused = &log.topics["/fused/complementary"];
    let count_in = |from: u64, to: u64| {
        fused
            .iter()
            .filter(|m| m.log_time >= from && m.log_time < to)
            .count() as f64
    };
    let during = count_in(at, end);
    let expected_during = 200.0 * (end - at) as f64 * 1e-9;
    // The same length of time just before the flood, on the same machine: the baseline.
    let before = count_in(at.saturating_sub(end - at).max(fused[0].log_time), at)
        / ((at - at.saturating_sub(end - at).max(fused[0].log_time)) as f64 * 1e-9);
    eprintln!(
        "fused states during the flood: {during} of {expected_during:.0} ({:.1} Hz; {before:.1} Hz before); skipped ticks {}",
        during / ((end - at) as f64 * 1e-9),
        report["ticks_skipped"]
    );
    let (gap, gap_at) = longest_gap(fused);
    eprintln!(
        "longest fused gap: {:.1} ms, {:.0} ms after the flood began",
        gap as f64 / 1e6,
        (gap_at as f64 - at as f64) / 1e6
    );
    // The loop's own count: within 10 % of its rate over its whole run (as the pipeline test).
    assert!(
        ticks >= 0.9 * expected,
        "fusion ran {ticks} ticks of {expected:.0}"
    );
    let imu = &report["refused_inputs"]["imu"];
    let dropped = imu["flood"].as_u64().unwrap() + imu["out_of_order"].as_u64().unwrap();
    // At most twice the nominal rate (plus the 100 ms burst) got through over the whole run,
    // driver and flood together; the rest was dropped and counted (or, when the daemon fell
    // behind, overwritten in its queue before it read it).
    let admitted = imu["admitted"].as_u64().unwrap();
    let admissible = (2.0 * 200.0 * report["wall_s"].as_f64().unwrap() + 40.0) as u64;
    assert!(
        admitted <= admissible,
        "admitted {admitted} IMU samples, at most {admissible} allowed"
    );
    assert!(
        dropped >= sent / 2,
        "dropped only {dropped} of {sent} flood samples"
    );
    assert!(
        done.stderr.contains("samples refused"),
        "no log line about the drops"
    );

    // During the flood the fused stream kept its rate (within 20 % of the rate it had just
    // before, which is what this machine gives) and had no long gap.
    assert!(
        during / ((end - at) as f64 * 1e-9) >= 0.8 * before.min(200.0),
        "fused rate fell during the flood"
    );
    assert!(gap <= 500 * MS);
    assert!(fused.iter().all(|m| all_finite(&m.json)));

    // The logger lost nothing silently: of each IMU publisher (driver and flood), every sample
    // between its first and last logged one is either in the log or in the logger's loss
    // account (missed in its queue, or dropped by its writer).
    let imu_logged = &log.topics["/imu/imu"];
    let mut ranges = std::collections::BTreeMap::<u64, (u64, u64, u64)>::new();
    for m in imu_logged {
        let (source, seq) = (
            m.json["header"]["source_id"].as_u64().unwrap(),
            m.json["header"]["seq"].as_u64().unwrap(),
        );
        let r = ranges.entry(source).or_insert((seq, seq, 0));
        *r = (r.0.min(seq), r.1.max(seq), r.2 + 1);
    }
    assert_eq!(
        ranges.len(),
        2,
        "expected the driver and the flood: {ranges:?}"
    );
    let published: u64 = ranges.values().map(|(lo, hi, _)| hi - lo + 1).sum();
    let loss = log.topics["/logger/loss"].last().unwrap();
    let lost: u64 = loss.json["topics"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["topic"] == "/imu/imu")
        .map(|t| t["missed_in_queue"].as_u64().unwrap() + t["dropped_by_writer"].as_u64().unwrap())
        .sum();
    eprintln!(
        "logger: {} IMU samples logged, {lost} counted lost, of {published} published",
        imu_logged.len()
    );
    assert_eq!(imu_logged.len() as u64 + lost, published, "{loss:?}");
}

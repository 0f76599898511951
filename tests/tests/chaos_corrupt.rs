//! `shmfusion chaos corrupt imu`: a second publisher sends NaN, infinite and out-of-range
//! values, a repeated sequence number and a time going backwards, in turn. The health monitor
//! counts every one by kind, the fusion daemon refuses every one, and no fused state is NaN.

use shmfusion_tests::running::{all_finite, health_of, longest_gap, Pipeline};

const MS: u64 = 1_000_000;

#[test]
fn corrupt_samples_are_counted_and_never_reach_the_fused_state() {
    let pipeline = Pipeline::start("corrupt");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let corrupt = pipeline.chaos(&["corrupt", "imu", "--rate", "100", "--duration", "1"]);
    let done = pipeline.finish(std::time::Duration::from_secs_f64(1.5));
    assert!(done.output.status.success(), "{}", done.stderr);
    let sent = &corrupt["corrupt"];
    eprintln!("sent: {sent}");
    let kinds = [
        "non_finite",
        "out_of_range",
        "time_backwards",
        "duplicate_seq",
    ];
    let total: u64 = kinds.iter().map(|k| sent[k].as_u64().unwrap()).sum();
    assert_eq!(total, corrupt["published"].as_u64().unwrap());
    assert!(
        kinds.iter().all(|k| sent[k].as_u64().unwrap() >= 10),
        "{sent}"
    );

    // The health monitor's last report counts each kind exactly.
    let log = done.log();
    let last = health_of(&log, "/imu/imu").pop().expect("no health report");
    eprintln!("health counted: {}", last.entry["corrupt"]);
    for k in kinds {
        assert_eq!(last.entry["corrupt"][k], sent[k], "health: {k}");
    }
    // The fusion daemon refused each one, by the same kinds.
    let refused = &done.process("fusion")["report"]["refused_inputs"]["imu"];
    eprintln!("fusion refused: {refused}");
    for k in kinds {
        assert_eq!(refused[k], sent[k], "fusion: {k}");
    }

    // No fused state is NaN, and the stream had no long gap.
    let fused = &log.topics["/fused/complementary"];
    assert!(
        fused.iter().all(|m| all_finite(&m.json)),
        "a fused state held NaN or infinity"
    );
    let (gap, _) = longest_gap(fused);
    eprintln!("longest fused gap: {:.1} ms", gap as f64 / 1e6);
    assert!(gap <= 500 * MS);
    // The corrupt samples are in the log as they came (NaN as null), nothing was hidden.
    let imu = &log.topics["/imu/imu"];
    assert!(imu
        .iter()
        .any(|m| m.json["specific_force_m_s2"][0].is_null()));
}

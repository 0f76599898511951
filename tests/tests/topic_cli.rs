//! `shmfusion echo` and `shmfusion hz` against a running pipeline.

use shmfusion_tests::run;
use shmfusion_tests::running::Pipeline;

#[test]
fn echo_prints_consecutive_samples_and_hz_the_rate() {
    let pipeline = Pipeline::start("topic");
    let prefix = pipeline.prefix.clone();
    let out = run(
        "shmfusion",
        &[
            "echo",
            "fused/complementary",
            "--prefix",
            &prefix,
            "--count",
            "20",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let states: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(states.len(), 20);
    assert!(states.iter().all(|s| s["estimator"] == "complementary"));
    let seqs: Vec<u64> = states
        .iter()
        .map(|s| s["header"]["seq"].as_u64().unwrap())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1), "{seqs:?}");

    // The human form: one block per sample, `---` between them.
    let out = run(
        "shmfusion",
        &["echo", "imu/imu", "--prefix", &prefix, "--count", "2"],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("---\n").count(), 2, "{text}");
    // Fields in their payload order.
    assert!(text.contains("header:\n  seq: "), "{text}");

    let out = run(
        "shmfusion",
        &[
            "hz",
            "imu/imu",
            "--prefix",
            &prefix,
            "--duration",
            "2.5",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last: serde_json::Value = serde_json::from_str(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .last()
            .expect("a report"),
    )
    .unwrap();
    // The simulated IMU stamps its scheduled instants: 200 Hz by its publish times too, within
    // what a late wake-up of the driver moves them.
    let rate = last["rate_hz"].as_f64().unwrap();
    assert!((rate - 200.0).abs() < 10.0, "{last}");
    assert_eq!(last["gaps"], 0, "{last}");
    pipeline.finish(std::time::Duration::ZERO);
}

#[test]
fn a_bad_channel_is_refused_with_status_2() {
    for bad in ["imu", "nosuch/imu", "imu/a b"] {
        let out = run(
            "shmfusion",
            &["echo", bad, "--prefix", "unused", "--count", "1"],
        );
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(bad.split('/').next().unwrap()), "{err}");
        let out = run("shmfusion", &["hz", bad, "--prefix", "unused"]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
    }
}

//! `shmfusion up --duration 3` runs the whole default pipeline as separate processes; the MCAP
//! log it leaves holds every channel at its rate, without gaps, with fused attitude matching the
//! simulated motion, and nothing is left in shared memory.

use shm_types::{sensor_status, SensorIndex};
use shmfusion_config::{Config, Role};
use shmfusion_tests::{leftovers, read_log, run, unique_prefix};

const DURATION_S: f64 = 3.0;

#[test]
fn up_runs_the_default_pipeline_and_logs_every_channel() {
    let prefix = unique_prefix("pipe");
    let dir = tempfile::tempdir().unwrap();
    let log_dir = dir.path().join("logs");
    let out = run(
        "shmfusion",
        &[
            "up",
            "--duration",
            &DURATION_S.to_string(),
            "--prefix",
            &prefix,
            "--log-dir",
            log_dir.to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "up failed: {:?}\n{stderr}",
        out.status
    );

    // `up` prints the MCAP path, and every child exited with status 0.
    let mcap_path = stdout
        .lines()
        .find(|l| l.ends_with(".mcap"))
        .unwrap_or_else(|| panic!("no MCAP path printed:\n{stdout}"));
    let summary_path = mcap_path.replace(".mcap", ".summary.json");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_path).unwrap()).unwrap();
    let processes = summary["processes"].as_array().unwrap();
    assert_eq!(processes.len(), 9);
    for p in processes {
        assert_eq!(p["exit"], "exit 0", "{p}");
        assert_eq!(p["restarts"], 0, "{p}");
    }

    let log = read_log(std::path::Path::new(mcap_path)).unwrap();
    // A healthy start is no flood anywhere (a 5 Hz GNSS has only a sample or two in the first
    // part of its rate window, which is no rate yet).
    for m in &log.topics["/health/health"] {
        for e in m.json["entries"].as_array().unwrap() {
            assert_ne!(
                e["state"], 4,
                "{} called FLOOD at start-up: {}",
                e["name"], m.json
            );
        }
    }
    let expected = [
        ("/imu/imu", 200.0),
        ("/magnetometer/magnetometer", 50.0),
        ("/climate/climate", 10.0),
        ("/ultrasonic/ultrasonic", 10.0),
        ("/gnss/gnss", 5.0),
        ("/fused/complementary", 200.0),
        ("/fused/gravity_kf", 100.0),
        ("/fused/lns", 100.0),
        ("/fused/error_state", 100.0),
        ("/fused/mekf", 200.0),
        // A command per state of the controller's estimator (mekf, 200 Hz).
        ("/command/controller", 200.0),
        ("/health/health", 1.0),
        ("/truth/imu", 200.0),
    ];
    assert_eq!(log.topics.len(), expected.len(), "{:?}", log.topics.keys());
    for (topic, rate) in expected {
        let messages = log
            .topics
            .get(topic)
            .unwrap_or_else(|| panic!("{topic} missing"));
        assert_eq!(log.message_encodings[topic], "json");
        assert_eq!(log.schema_encodings[topic], "jsonschema");
        // Within 10 % of rate × the time the channel was published (at least one sample either
        // way for the slow channels, whose count is a handful). Processes start in order and
        // stop in reverse, so each channel's span is measured from its own log; the drivers,
        // started last and stopped first, cover the whole --duration.
        // The health monitor also publishes a report at every change of state (trigger 1);
        // its rate is that of the periodic ones, over their own span.
        let periodic: Vec<_> = messages
            .iter()
            .filter(|m| topic != "/health/health" || m.json["trigger"] == 0)
            .collect();
        let span_s = (periodic.last().unwrap().log_time - periodic[0].log_time) as f64 * 1e-9;
        // (The 1 Hz health report has only two or three samples in the run: its span says
        // little; its count and gap-free sequence are checked.)
        assert!(
            rate * DURATION_S < 10.0 || span_s >= DURATION_S - 1.0,
            "{topic}: published for only {span_s:.2} s"
        );
        let nominal = rate * span_s + 1.0;
        let tolerance = (0.1 * nominal).max(1.0);
        let count = periodic.len() as f64;
        assert!(
            (count - nominal).abs() <= tolerance,
            "{topic}: {count} messages in {span_s:.3} s, expected {nominal:.1} ± {tolerance:.1}"
        );
        for pair in messages.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            assert_eq!(b.sequence, a.sequence + 1, "{topic}: sequence gap");
            assert!(
                b.log_time > a.log_time,
                "{topic}: sample time not increasing"
            );
            assert!(
                b.publish_time > a.publish_time,
                "{topic}: publish time not increasing"
            );
            assert_eq!(b.json["header"]["seq"].as_u64(), Some(b.sequence as u64));
            assert_eq!(b.json["header"]["sample_ns"].as_u64(), Some(b.log_time));
        }
    }

    // Every estimator's states are finite throughout, and name their estimator.
    for estimator in ["complementary", "gravity_kf", "lns", "error_state", "mekf"] {
        for m in &log.topics[&format!("/fused/{estimator}")] {
            assert_eq!(m.json["estimator"], estimator);
            let numbers = [
                "attitude_wxyz",
                "angular_rate_rad_s",
                "acceleration_m_s2",
                "velocity_m_s",
                "position_m",
                "covariance_diagonal",
            ]
            .iter()
            .flat_map(|k| m.json[k].as_array().unwrap().clone())
            .chain(
                ["roll_rad", "pitch_rad", "yaw_rad"]
                    .iter()
                    .map(|k| m.json[k].clone()),
            );
            for x in numbers {
                // serde_json writes a non-finite float as null.
                assert!(
                    x.as_f64().is_some_and(f64::is_finite),
                    "{estimator}: {}",
                    m.json
                );
            }
        }
    }

    // The fused attitude follows the simulated motion within 1°.
    let epoch: u64 = log.metadata["shmfusion"]["motion_epoch_ns"]
        .parse()
        .unwrap();
    let config = Config::load(None).unwrap();
    let Role::Sensor(imu) = &config.process("imu").unwrap().role else {
        panic!("the default's imu is a sensor")
    };
    let trajectory = imu.sim.scenario.trajectory(imu.sim.seed);
    let euler_at = |t: f64| {
        let e = trajectory.truth(t).euler_rad;
        [e.x, e.y, e.z]
    };
    // Every IMU sample has its truth, at the same instant, and it is the trajectory's.
    let imu_times: Vec<u64> = log.topics["/imu/imu"].iter().map(|m| m.log_time).collect();
    let truths = &log.topics["/truth/imu"];
    let truth_times: Vec<u64> = truths.iter().map(|m| m.log_time).collect();
    assert_eq!(imu_times, truth_times);
    for m in truths.iter().step_by(50) {
        let t = (m.log_time as f64 - epoch as f64) * 1e-9;
        let roll = m.json["roll_rad"].as_f64().unwrap();
        assert!((roll - euler_at(t)[0]).abs() < 1e-9, "truth roll at {t}");
    }
    let fused = &log.topics["/fused/complementary"];
    let mut worst: f64 = 0.0;
    let mut worst_at = String::new();
    // A state whose IMU input went stale (the machine stalled the driver for more than 50 ms)
    // says so in its status bits; it is judged by that flag, not by its angles.
    let imu_stale = sensor_status::bit(SensorIndex::Imu, sensor_status::STALE) as u64;
    let fresh: Vec<_> = fused
        .iter()
        .filter(|m| m.json["status"].as_u64().unwrap() & imu_stale == 0)
        .collect();
    assert!(
        fresh.len() * 10 >= fused.len() * 9,
        "{} of {} fused states had a stale IMU",
        fused.len() - fresh.len(),
        fused.len()
    );
    for m in fresh {
        let t = (m.log_time as f64 - epoch as f64) * 1e-9;
        let truth = euler_at(t);
        let roll = m.json["roll_rad"].as_f64().unwrap();
        let pitch = m.json["pitch_rad"].as_f64().unwrap();
        let error = (roll - truth[0]).abs().max((pitch - truth[1]).abs());
        if error > worst {
            worst_at = format!(
                "t={t:.3}s roll {roll:.4} vs {:.4}, pitch {pitch:.4} vs {:.4}, status {}, tick {}",
                truth[0], truth[1], m.json["status"], m.json["tick"]
            );
        }
        worst = worst.max(error);
    }
    assert!(
        worst.to_degrees() < 1.0,
        "roll/pitch error up to {:.3}° at {worst_at}",
        worst.to_degrees()
    );
    // The motion really moved during the run (the test would be empty at rest).
    let moved = fused
        .iter()
        .any(|m| m.json["roll_rad"].as_f64().unwrap().abs() > 0.05);
    assert!(moved, "the simulated roll never exceeded 3°");

    python_reader_agrees(std::path::Path::new(mcap_path), &log);
    assert!(
        leftovers(&prefix).is_empty(),
        "left behind: {:?}",
        leftovers(&prefix)
    );
}

/// The `mcap` Python package (an independent reader) sees the same topics and counts. CI
/// installs it (`.ci/run`); elsewhere the check is skipped, loudly, when it is missing.
fn python_reader_agrees(path: &std::path::Path, log: &shmfusion_tests::Log) {
    if !shmfusion_tests::python::has_module("mcap") {
        return;
    }
    let script = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/mcap_counts.py"
    ));
    let stdout = shmfusion_tests::python::run_script(script, &[path]);
    let seen: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    for (topic, messages) in &log.topics {
        let t = &seen["topics"][topic];
        assert_eq!(
            t["count"].as_u64(),
            Some(messages.len() as u64),
            "{topic}: {seen}"
        );
        assert_eq!(t["schema_encoding"], "jsonschema");
        assert_eq!(t["message_encoding"], "json");
    }
    assert_eq!(seen["topics"].as_object().unwrap().len(), log.topics.len());
    assert!(seen["metadata"]
        .as_array()
        .unwrap()
        .contains(&"shmfusion".into()));
}

//! `shmfusion up --duration 3` runs the whole default pipeline as separate processes (the live
//! view on a port of its own); the MCAP log it leaves holds every channel at its rate, without
//! gaps, with fused attitude matching the simulated motion, Foxglove's well-known messages beside
//! the records and every process's log lines; every message validates against its schema with
//! independent validators; and nothing is left in shared memory.

use shm_types::{sensor_status, SensorKind};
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
            "--foxglove",
            "127.0.0.1:0",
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
    // Every process of the default configuration, the live view included.
    let expected = shmfusion_tests::running::processes_of(None, true);
    assert_eq!(processes.len(), expected.len(), "{expected:?}");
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
    // Every channel the default configuration publishes, at the rate it says (a controller
    // woken by its estimator's states commands at that estimator's rate), with the sixth sensor
    // among them at 50 Hz: it is the one a new kind was proved by.
    let config = Config::load(None).unwrap();
    let channels = shmfusion_config::channels::published_channels(&config);
    let expected: Vec<(String, f64)> = channels.iter().map(|c| (c.topic(), c.rate_hz)).collect();
    assert!(
        expected.contains(&("/odometry/odometry".to_string(), 50.0)),
        "{expected:?}"
    );
    // Beside them: Foxglove's well-known messages, the log lines and the logger's loss account.
    let estimators: Vec<String> = config
        .estimators()
        .map(|(_, _, e)| e.name.clone())
        .collect();
    let mut well_known: Vec<String> = vec![
        "/gnss/gnss/fix".into(),
        "/truth/imu/transform".into(),
        "/log".into(),
    ];
    for e in &estimators {
        well_known.push(format!("/fused/{e}/transform"));
        well_known.push(format!("/fused/{e}/pose"));
    }
    assert_eq!(
        log.topics.len(),
        expected.len() + well_known.len() + 1,
        "{:?}",
        log.topics.keys()
    );
    for topic in &well_known {
        assert_eq!(log.message_encodings[topic], "protobuf", "{topic}");
        assert!(!log.topics[topic].is_empty(), "{topic} is empty");
    }
    // Each state, fix and truth has its well-known message.
    for e in &estimators {
        let states = log.topics[&format!("/fused/{e}")].len();
        assert_eq!(log.topics[&format!("/fused/{e}/transform")].len(), states);
        assert_eq!(log.topics[&format!("/fused/{e}/pose")].len(), states);
    }
    let loss = &log.topics["/logger/loss"];
    assert_eq!(loss.last().unwrap().json["total"], 0, "{:?}", loss);
    // Log times are Unix time (the timeline shows the day of the run), the headers' monotonic.
    let unix_now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    for messages in log.topics.values() {
        for m in messages {
            assert!(
                m.unix_log_time < unix_now && unix_now - m.unix_log_time < 600_000_000_000,
                "log time {} is not of this run",
                m.unix_log_time
            );
            if !m.json.is_null() && m.json.get("header").is_some() {
                let header = &m.json["header"];
                assert_eq!(header["sample_unix_ns"].as_u64(), Some(m.unix_log_time));
            }
        }
    }
    // A health report has one entry per watched publisher: every channel but its own.
    for m in &log.topics["/health/health"] {
        let entries = m.json["entries"].as_array().unwrap();
        assert_eq!(entries.len(), expected.len() - 1);
        // The sixth sensor is watched like the others.
        assert!(
            entries
                .iter()
                .any(|e| e["publisher"] == "/odometry/odometry"),
            "odometry not watched: {}",
            m.json
        );
    }
    for (topic, rate) in &expected {
        let (topic, rate) = (topic.as_str(), *rate);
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
            .filter(|m| topic != "/health/health" || m.json["trigger"] == "periodic")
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

    // Every estimator's states are finite throughout, and name their estimator. Velocity and
    // position are there exactly when the estimator estimates them (a variance, not null).
    for estimator in &estimators {
        for m in &log.topics[&format!("/fused/{estimator}")] {
            assert_eq!(m.json["estimator"], estimator.as_str());
            let variance = m.json["covariance_diagonal"].as_array().unwrap();
            assert_eq!(variance.len(), 15);
            assert_eq!(m.json.get("velocity_m_s").is_some(), !variance[3].is_null());
            assert_eq!(m.json.get("position_m").is_some(), !variance[6].is_null());
            let numbers = [
                "attitude_wxyz",
                "angular_rate_rad_s",
                "acceleration_m_s2",
                "velocity_m_s",
                "position_m",
            ]
            .iter()
            .filter_map(|k| m.json.get(*k))
            .flat_map(|v| v.as_array().unwrap().clone())
            .chain(variance.iter().filter(|v| !v.is_null()).cloned())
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
    let imu_stale = sensor_status::bit(SensorKind::Imu, sensor_status::STALE) as u64;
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
    python_validates(std::path::Path::new(mcap_path), &config);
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
        assert_eq!(t["schema_encoding"], log.schema_encodings[topic]);
        assert_eq!(t["message_encoding"], log.message_encodings[topic]);
    }
    assert_eq!(seen["topics"].as_object().unwrap().len(), log.topics.len());
    assert!(seen["metadata"]
        .as_array()
        .unwrap()
        .contains(&"shmfusion".into()));
}

/// Every message validates against its own schema with validators that know nothing of
/// shmfusion (`jsonschema`; Google's protobuf runtime for the well-known messages), and the
/// well-known messages say what Foxglove's panels need: a transform from `world` to each
/// estimator's body frame, GNSS latitudes in degrees, every process's log lines by name.
fn python_validates(path: &std::path::Path, config: &Config) {
    if !["mcap", "jsonschema", "google.protobuf"]
        .iter()
        .all(|m| shmfusion_tests::python::has_module(m))
    {
        return;
    }
    let script = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/mcap_validate.py"
    ));
    let stdout = shmfusion_tests::python::run_script(script, &[path]);
    let seen: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    assert_eq!(seen["errors"], serde_json::json!([]), "{seen}");
    for (topic, t) in seen["topics"].as_object().unwrap() {
        assert_eq!(t["invalid"], 0, "{topic}: {t}");
        assert!(t["count"].as_u64().unwrap() > 0, "{topic}");
    }
    let frames = seen["decoded"]["frames"].as_array().unwrap();
    for child in ["complementary", "gravity_kf", "lns", "error_state", "truth"] {
        let pair = serde_json::json!(["world", format!("base_link_{child}")]);
        assert!(frames.contains(&pair), "{pair} not in {frames:?}");
    }
    // The default GNSS simulation is near 50.2° N.
    for latitude in seen["decoded"]["latitudes"].as_array().unwrap() {
        let latitude = latitude.as_f64().unwrap();
        assert!((1.0..90.0).contains(&latitude), "latitude {latitude}");
    }
    let names = seen["decoded"]["log_names"].as_array().unwrap();
    for process in config
        .processes
        .iter()
        .map(|p| p.name.as_str())
        .chain(["up"])
    {
        assert!(
            names.contains(&process.into()),
            "no log line of {process}: {names:?}"
        );
    }
}

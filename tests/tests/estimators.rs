//! The fusion daemon runs every configured estimator side by side: each publishes its own
//! fused-state service at its own rate, with finite states, and a configured sensor that sends
//! nothing is flagged stale in every estimator's status bits (and never used).
//!
//! Only the IMU driver, the daemon and the logger run; the configured magnetometer is never
//! started.

use shm_types::{sensor_status, SensorKind};
use shmfusion_tests::{leftovers, read_log, unique_prefix, write_config, Started};

const DURATION_S: f64 = 3.0;

#[test]
fn every_estimator_publishes_its_own_service_and_flags_a_silent_sensor() {
    let prefix = unique_prefix("est");
    let dir = tempfile::tempdir().unwrap();
    let config = write_config(
        dir.path(),
        "estimators.toml",
        &format!(
            r#"
prefix = "{prefix}"
log_dir = "{}"

[[process]]
name = "imu"
kind = "imu"
rate_hz = 200.0
source = "sim"

[[process]]
name = "magnetometer"
kind = "magnetometer"
rate_hz = 50.0
source = "sim"

[[process]]
name = "fusion"
kind = "fusion"
rate_hz = 200.0

[[process.estimator]]
name = "fast"
kind = "complementary"
tau_s = 0.5

[[process.estimator]]
name = "slow"
kind = "gravity_kf"
rate_hz = 40.0

[[process]]
name = "logger"
kind = "logger"
"#,
            dir.path().display()
        ),
    );
    let mcap = dir.path().join("run.mcap");
    let duration = DURATION_S.to_string();
    let common = |name: &'static str| {
        vec![
            "--name".to_string(),
            name.to_string(),
            "--config".to_string(),
            config.display().to_string(),
            "--duration".to_string(),
            duration.clone(),
        ]
    };
    let spawn = |program: &str, v: Vec<String>| {
        let v: Vec<&str> = v.iter().map(String::as_str).collect();
        Started::spawn(program, &v)
    };
    let mut logger_args = common("logger");
    logger_args.extend(["--output".to_string(), mcap.display().to_string()]);
    let logger = spawn("shmfusion-logger", logger_args);
    let fusion = spawn("shmfusion-fusion", common("fusion"));
    let imu = spawn("shmfusion-imu", common("imu"));
    for (name, started) in [("imu", imu), ("fusion", fusion), ("logger", logger)] {
        let out = started.wait();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    let log = read_log(&mcap).unwrap();
    let mag_stale = sensor_status::bit(SensorKind::Magnetometer, sensor_status::STALE) as u64;
    let mag_used = sensor_status::bit(SensorKind::Magnetometer, sensor_status::USED) as u64;
    let imu_used = sensor_status::bit(SensorKind::Imu, sensor_status::USED) as u64;
    for (estimator, rate) in [("fast", 200.0), ("slow", 40.0)] {
        let states = log
            .topics
            .get(&format!("/fused/{estimator}"))
            .unwrap_or_else(|| panic!("no service of {estimator}: {:?}", log.topics.keys()));
        // Each state refers to its own tick: consecutive ones are as many periods apart as
        // their tick numbers, except where the loop moved its phase to follow the IMU's (by
        // less than half a loop period; rarely, as the IMU's wake-up times wander with the
        // machine's load).
        let period_ns = 1e9 / rate;
        let loop_period_ns = 1e9 / 200.0;
        let mut phase_moves = 0;
        for pair in states.windows(2) {
            let gap = (pair[1].log_time - pair[0].log_time) as f64;
            let ticks =
                pair[1].json["tick"].as_u64().unwrap() - pair[0].json["tick"].as_u64().unwrap();
            assert!(ticks >= 1, "{estimator}: tick numbers go up");
            let moved = gap - ticks as f64 * period_ns;
            if moved.abs() > 1e3 {
                phase_moves += 1;
                assert!(
                    moved.abs() <= loop_period_ns / 2.0 + 1.0,
                    "{estimator}: moved by {moved} ns between ticks {} and {}",
                    pair[0].json["tick"],
                    pair[1].json["tick"]
                );
            }
        }
        assert!(
            phase_moves * 10 <= states.len(),
            "{estimator}: the phase moved {phase_moves} times in {} states",
            states.len()
        );
        let span_s = (states.last().unwrap().log_time - states[0].log_time) as f64 * 1e-9;
        let expected = rate * span_s + 1.0;
        assert!(
            (states.len() as f64 - expected).abs() <= (0.1 * expected).max(2.0),
            "{estimator}: {} states in {span_s:.2} s at {rate} Hz",
            states.len()
        );
        assert!(
            span_s > DURATION_S - 1.5,
            "{estimator}: only {span_s:.2} s of states"
        );
        for m in states {
            assert_eq!(m.json["estimator"], estimator);
            for key in ["roll_rad", "pitch_rad", "yaw_rad"] {
                assert!(
                    m.json[key].as_f64().is_some_and(f64::is_finite),
                    "{}",
                    m.json
                );
            }
            let status = m.json["status"].as_u64().unwrap();
            assert_ne!(
                status & mag_stale,
                0,
                "{estimator}: silent magnetometer not stale"
            );
            assert_eq!(
                status & mag_used,
                0,
                "{estimator}: silent magnetometer used"
            );
        }
        let used = states
            .iter()
            .filter(|m| m.json["status"].as_u64().unwrap() & imu_used != 0)
            .count();
        assert!(
            used * 10 >= states.len() * 9,
            "{estimator}: IMU used in {used} states only"
        );
    }
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

//! `shmfusion eval` as a user runs it: a simulated drive measured against its truth (every
//! estimator in the table, the JSON, the plot and the per-output CSV with status bits), the
//! ground LNS against the dissertation's printed one on both MPU-6050 presets, and bad input
//! refused with status 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shmfusion(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shmfusion")
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../config/examples/{name}"))
}

/// Simulates `scenario` for `duration` s with `config`'s rig and returns `eval --json`'s report
/// (with `extra` arguments).
fn evaluate(
    config: &Path,
    scenario: &str,
    duration: &str,
    seed: u64,
    dir: &Path,
    extra: &[&str],
) -> serde_json::Value {
    // (A script's scenario is a path: its file name names the CSV.)
    let name = Path::new(scenario).file_name().unwrap().to_str().unwrap();
    let csv = dir.join(format!("{name}-{seed}.csv"));
    let (config, csv_path) = (config.to_str().unwrap(), csv.to_str().unwrap());
    let seed = seed.to_string();
    let sim = shmfusion(&[
        "sim",
        "--config",
        config,
        "--scenario",
        scenario,
        "--duration",
        duration,
        "--seed",
        &seed,
        "--output",
        csv_path,
    ]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let mut args = vec!["eval", "--config", config, "--input", csv_path, "--json"];
    args.extend_from_slice(extra);
    let eval = shmfusion(&args);
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    serde_json::from_slice(&eval.stdout).expect("eval --json prints JSON")
}

fn estimator<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["estimator"] == name)
        .unwrap_or_else(|| panic!("no {name} in {report}"))
}

fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn a_drive_is_measured_against_its_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (plot, rows) = (dir.path().join("errors.svg"), dir.path().join("errors.csv"));
    let report = evaluate(
        &example("nav-imu.toml"),
        "straight",
        "60",
        3,
        dir.path(),
        &[
            "--plot",
            plot.to_str().unwrap(),
            "--output",
            rows.to_str().unwrap(),
        ],
    );
    for name in [
        "complementary",
        "gravity_kf",
        "lns",
        "lns_dissertation",
        "error_state",
    ] {
        let e = estimator(&report, name);
        assert!(number(&e["outputs"]) > 1000.0, "{name}: {e}");
        assert!(number(&e["roll_rms_deg"]) <= number(&e["roll_max_deg"]));
    }
    // The ground LNS on a minute's drive with a stop: tilt within 0.3° RMS, and c of
    // err = c·t² over the minute at most half the dissertation's 0.012.
    let lns = estimator(&report, "lns");
    assert!(number(&lns["roll_rms_deg"]) <= 0.3 && number(&lns["pitch_rms_deg"]) <= 0.3);
    let c = number(&lns["growth_c_m_s2"]);
    assert!(c <= 0.006, "c = {c}");
    assert_eq!(number(&lns["checkpoints"][0]["t_s"]), 10.0);
    assert!(lns["checkpoints"][2]["position_m"].is_number());
    assert!(
        lns["checkpoints"][3]["position_m"].is_null(),
        "a 60 s run has no 300 s figure"
    );
    // Attitude-only estimators have no position figures.
    assert!(estimator(&report, "complementary")["growth_c_m_s2"].is_null());

    let text = std::fs::read_to_string(&rows).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,estimator,roll_err_deg,pitch_err_deg,yaw_err_deg,vel_err_m_s,pos_err_m,status"
    );
    let first = lines.next().unwrap();
    let status: u32 = first.rsplit(',').next().unwrap().parse().unwrap();
    assert!(status & 1 != 0, "the IMU-used bit in {first}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

/// A patrol that sets off at once, with no rest to learn the gyro's bias from before its first
/// stop 40 s later: 3 m/s legs and 90° turns.
const PATROL_FROM_THE_START: &str = "repeat = true
[[segment]]
duration_s = 3
accel_m_s2 = 1
[[segment]]
duration_s = 15
[[segment]]
duration_s = 4.5
yaw_rate_deg_s = 20
[[segment]]
duration_s = 10
[[segment]]
duration_s = 4.5
yaw_rate_deg_s = -20
[[segment]]
duration_s = 3
accel_m_s2 = -1
[[segment]]
duration_s = 5
";

/// Dead reckoning as a user measures it (issue 16's done-when): the IMU and the wheels, no GNSS,
/// 300 s of each drive; the error-state filter ends within 5 m of the truth, the ground LNS
/// within 10 m, neither reset. Besides the simulator's drives, a patrol that sets off at once:
/// the wheels' yaw rate, whose error grows with the speed, then taught the gyro a false bias
/// before any rest did, and the filter ended 17 m off. (The estimators' own test runs more
/// seeds of the simulator's drives through the engine.)
#[test]
fn dead_reckoning_on_imu_and_wheels_stays_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let patrol = dir.path().join("patrol.toml");
    std::fs::write(&patrol, PATROL_FROM_THE_START).unwrap();
    for (scenario, seed) in [
        ("straight", 7),
        ("manoeuvre", 8),
        (patrol.to_str().unwrap(), 1),
    ] {
        let report = evaluate(
            &example("nav-odometry.toml"),
            scenario,
            "300",
            seed,
            dir.path(),
            &[],
        );
        for (name, bound_m) in [("error_state", 5.0), ("lns", 10.0)] {
            let e = estimator(&report, name);
            let at_300 = &e["checkpoints"][3];
            assert_eq!(number(&at_300["t_s"]), 300.0, "{e}");
            let error_m = number(&at_300["position_m"]);
            assert!(
                error_m <= bound_m,
                "{scenario} seed {seed}: {name} {error_m:.2} m off after 300 s"
            );
            assert_eq!(number(&e["resets"]), 0.0, "{scenario}: {name} reset: {e}");
        }
    }
}

/// The ground LNS against the dissertation's printed one, on the simulator's MPU-6050 and on
/// the dissertation's own device (`mpu6050-seed`: its calibration residuals, 35–70 Hz packets):
/// over four seeds of a straight minute's drive, the median c is at most half the printed
/// model's.
#[test]
fn the_ground_lns_at_least_halves_the_printed_models_growth() {
    let dir = tempfile::tempdir().unwrap();
    for config in ["nav-imu.toml", "dissertation.toml"] {
        let mut ground = Vec::new();
        let mut printed = Vec::new();
        for seed in 1..=4 {
            let report = evaluate(&example(config), "straight", "60", seed, dir.path(), &[]);
            ground.push(number(&estimator(&report, "lns")["growth_c_m_s2"]));
            printed.push(number(
                &estimator(&report, "lns_dissertation")["growth_c_m_s2"],
            ));
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[1] + v[2]) / 2.0
        };
        let (g, p) = (median(&mut ground), median(&mut printed));
        eprintln!("{config}: median c ground {g:.5}, printed {p:.5} m/s²");
        assert!(
            g <= 0.5 * p,
            "{config}: ground {ground:?} printed {printed:?}"
        );
        assert!(g <= 0.006, "{config}: ground {ground:?}");
    }
}

#[test]
fn bad_input_is_refused_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.csv");
    let out = shmfusion(&["eval", "--input", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.csv"));
    let not_sim = dir.path().join("not-sim.csv");
    std::fs::write(&not_sim, "a,b\n1,2\n").unwrap();
    let out = shmfusion(&["eval", "--input", not_sim.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = shmfusion(&["eval", "--input", not_sim.to_str().unwrap(), "--skip", "-1"]);
    assert_eq!(out.status.code(), Some(2));
}

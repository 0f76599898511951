//! `shmfusion sim` as a user runs it: the same seed writes the same bytes, the file reads back
//! with the library's reader, a script scenario works, and bad arguments are refused with
//! status 2 and nothing written.

use std::process::{Command, Output};

use shmfusion_sim::csv::read_sim_csv;
use shmfusion_sim::SensorSample;

fn shmfusion(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shmfusion")
}

fn sim(scenario: &str, seed: &str, output: &std::path::Path) -> Output {
    let out = output.to_str().unwrap();
    shmfusion(&[
        "sim",
        "--scenario",
        scenario,
        "--duration",
        "5",
        "--seed",
        seed,
        "--output",
        out,
    ])
}

#[test]
fn the_same_seed_writes_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.csv"),
        dir.path().join("b.csv"),
        dir.path().join("c.csv"),
    );
    for (path, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
        let out = sim("manoeuvre", seed, path);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (a_bytes, b_bytes, c_bytes) = (
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        std::fs::read(&c).unwrap(),
    );
    assert!(a_bytes == b_bytes, "same seed, different files");
    assert!(a_bytes != c_bytes, "another seed, the same file");
    // The embedded default's six simulated sensors: 200 + 50 + 10 + 10 + 5 + 50 Hz for 5 s.
    let records = read_sim_csv(&a).unwrap();
    assert_eq!(records.len(), 5 * 325);
    assert_eq!(
        records
            .iter()
            .filter(|r| matches!(r.measurement, SensorSample::Imu(_)))
            .count(),
        1000
    );
}

#[test]
fn a_script_scenario_and_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("drive.toml");
    std::fs::write(&script, "[[segment]]\nduration_s = 2\naccel_m_s2 = 1\n[[segment]]\nduration_s = 2\naccel_m_s2 = -1\n").unwrap();
    let out_path = dir.path().join("s.csv");
    let out = sim(script.to_str().unwrap(), "1", &out_path);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = read_sim_csv(&out_path).unwrap().pop().unwrap();
    assert!(
        (last.truth.position_m.x - 4.0).abs() < 1e-9,
        "{}",
        last.truth.position_m
    );

    std::fs::write(&script, "[[segment]]\nduration_s = 0\n").unwrap();
    let bad = dir.path().join("bad.csv");
    let out = sim(script.to_str().unwrap(), "1", &bad);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("drive.toml:2: segment[0].duration_s = 0"),
        "{stderr}"
    );
    assert!(!bad.exists());
    for args in [
        ["sim", "--scenario", "loop", "--duration", "1", "--output"],
        [
            "sim",
            "--scenario",
            "static",
            "--duration",
            "-1",
            "--output",
        ],
        [
            "sim",
            "--scenario",
            "static",
            "--duration",
            "nan",
            "--output",
        ],
    ] {
        let mut args = args.to_vec();
        let path = bad.to_str().unwrap();
        args.push(path);
        let out = shmfusion(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!bad.exists());
    }
}

//! README.md's commands, run as a reader would (with short durations): each command run here is
//! checked to be in the README first, so the README cannot drift from what works.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// Runs `shmfusion ARGS` from the repository root, after checking that README.md shows
/// `shown` (the same command, with the README's own durations and paths).
fn run_shown(shown: &str, args: &[&str]) -> Output {
    let text = readme()
        .replace("\\\n", " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(text.contains(shown), "README.md no longer shows `{shown}`");
    let out = Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(args)
        .current_dir(root())
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shmfusion");
    assert!(
        out.status.success(),
        "shmfusion {args:?}: {:?}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn the_analysis_commands_work_as_shown() {
    let out = run_shown(
        "shmfusion calibrate accel --input tools/analysis/data/accel_table_6_3.csv",
        &[
            "calibrate",
            "accel",
            "--input",
            "tools/analysis/data/accel_table_6_3.csv",
        ],
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("[process.calibration.accel]"));
    let out = run_shown(
        "--rates 15,25,27,31,35,40,60",
        &["plan-rates", "--rates", "15,25,27,31,35,40,60", "--json"],
    );
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["best"]["f_min_hz"], 31.0, "{plan}");
}

#[test]
fn the_simulator_and_eval_commands_work_as_shown_and_plot_without_system_fonts() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let png = dir.path().join("run.png");
    run_shown(
        "shmfusion sim --config config/examples/nav-imu.toml --scenario straight --duration 300 --seed 1 --output run.csv",
        &[
            "sim", "--config", "config/examples/nav-imu.toml", "--scenario", "straight",
            "--duration", "20", "--seed", "1", "--output", csv.to_str().unwrap(),
        ],
    );
    run_shown(
        "shmfusion eval --config config/examples/nav-imu.toml --input run.csv --plot run.svg",
        &[
            "eval",
            "--config",
            "config/examples/nav-imu.toml",
            "--input",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
    );
    // A PNG has text drawn with the built-in font (no fontconfig, no system font).
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "{} bytes",
        bytes.len()
    );
}

#[test]
fn bare_shmfusion_prints_help_instead_of_running_the_pipeline() {
    let out = Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("Usage: shmfusion") && stderr.contains("up"),
        "{stderr}"
    );
    assert!(readme().contains("`shmfusion` alone prints its help"));
}

#[test]
fn usage_errors_read_like_clap_and_chaos_names_its_action_as_typed() {
    let out = Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(["up", "--duration", "-1"])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error: --duration -1"), "{stderr}");
    assert!(
        !stderr.contains("ERROR") && !stderr.contains('\x1b'),
        "{stderr}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(["chaos", "kill", "nosuch", "--prefix", "nopipelinehere"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error: chaos kill nosuch:"), "{stderr}");
    assert!(!stderr.contains("Kill"), "{stderr}");
    let out = Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(["up", "--foxglove", "nowhere"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected `off` or an IP address"));
}

#[test]
fn up_runs_as_shown() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = format!("readme{}", std::process::id());
    let out = run_shown(
        "[--foxglove ADDR|off]",
        &[
            "up",
            "--duration",
            "2",
            "--prefix",
            &prefix,
            "--foxglove",
            "off",
            "--log-dir",
            dir.path().to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mcap = stdout
        .lines()
        .find(|l| l.ends_with(".mcap"))
        .expect("the log's path");
    let stem = mcap.strip_suffix(".mcap").unwrap();
    assert!(
        Path::new(&format!("{stem}.summary.json")).is_file(),
        "README: <stem>.summary.json"
    );
    assert!(readme().contains("`<stem>.summary.json`"));
    // In a pipe: children's lines prefixed, no table, no colour.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr
            .lines()
            .any(|l| l.starts_with("publisher ") && l.contains("nominal")),
        "{stderr}"
    );
    assert!(!stderr.contains('\x1b'), "{stderr}");
}

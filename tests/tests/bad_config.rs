//! Bad configuration: `shmfusion up` names the file, the key and the value, exits with status 2
//! and starts nothing.

use shmfusion_tests::{leftovers, run, unique_prefix, write_config};

/// Runs `up` on `text` and returns its stderr, after checking that it refused and started nothing.
fn refused(text: Option<&str>, file_name: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = match text {
        Some(text) => write_config(dir.path(), file_name, text),
        None => dir.path().join(file_name),
    };
    let prefix = unique_prefix("cfg");
    let log_dir = dir.path().join("logs");
    let out = run(
        "shmfusion",
        &[
            "up",
            "--config",
            path.to_str().unwrap(),
            "--prefix",
            &prefix,
            "--log-dir",
            log_dir.to_str().unwrap(),
            "--duration",
            "1",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(path.to_str().unwrap()),
        "file not named: {stderr}"
    );
    assert!(!log_dir.exists(), "a log directory was created");
    assert!(leftovers(&prefix).is_empty(), "something was started");
    stderr
}

fn default_with(from: &str, to: &str) -> String {
    let text = shmfusion_config::DEFAULT_TOML;
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

#[test]
fn a_missing_file_is_named() {
    let stderr = refused(None, "absent.toml");
    assert!(stderr.contains("No such file"), "{stderr}");
}

#[test]
fn an_unknown_key_is_named_with_its_line_and_value() {
    let text = default_with(
        "rate_hz = 200.0\nsource",
        "rate_hz = 200.0\nspeed = 7\nsource",
    );
    let stderr = refused(Some(&text), "unknown.toml");
    let line = text.lines().position(|l| l == "speed = 7").unwrap() + 1;
    assert!(stderr.contains(&format!(":{line}:")), "{stderr}");
    assert!(stderr.contains("speed") && stderr.contains('7'), "{stderr}");
}

#[test]
fn a_wrong_type_is_named() {
    let text = default_with("rate_hz = 50.0", "rate_hz = \"fast\"");
    let stderr = refused(Some(&text), "type.toml");
    assert!(
        stderr.contains("rate_hz") && stderr.contains("\"fast\""),
        "{stderr}"
    );
}

#[test]
fn a_zero_rate_is_refused() {
    let text = default_with("rate_hz = 10.0", "rate_hz = 0");
    let stderr = refused(Some(&text), "zero.toml");
    assert!(stderr.contains("rate_hz = 0"), "{stderr}");
}

#[test]
fn a_negative_rate_is_refused() {
    let text = default_with("rate_hz = 5.0", "rate_hz = -5.0");
    let stderr = refused(Some(&text), "negative.toml");
    assert!(stderr.contains("rate_hz = -5.0"), "{stderr}");
}

#[test]
fn a_duplicate_process_name_is_refused() {
    let text = default_with("name = \"climate\"", "name = \"imu\"");
    let stderr = refused(Some(&text), "duplicate.toml");
    assert!(
        stderr.contains("imu") && stderr.contains("duplicate"),
        "{stderr}"
    );
}

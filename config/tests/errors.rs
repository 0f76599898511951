//! One test per class of configuration error: each checks the line, the key path, the value as
//! written and the message, and that the error displays as one line naming key and value.
//!
//! Most cases edit the embedded default in one place, so the expected line is where the edit is.
//! Process indices in the default: imu 0, magnetometer 1, climate 2, ultrasonic 3, gnss 4,
//! fusion 5, controller 6, health 7, logger 8.

use shmfusion_config::{Config, ConfigError, DEFAULT_TOML, MISSING};

const ORIGIN: &str = "config/bad.toml";

/// Key path of the default's first estimator.
const C: &str = "process[5] (fusion).estimator[0] (complementary).";

/// The default with `from` (which must occur exactly once) replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        DEFAULT_TOML.matches(from).count(),
        1,
        "`{from}` is not unique"
    );
    DEFAULT_TOML.replacen(from, to, 1)
}

/// 1-based line of the first occurrence of `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in text"));
    text[..at].matches('\n').count() + 1
}

/// 1-based line of the last occurrence of `needle`.
fn last_line_of(text: &str, needle: &str) -> usize {
    let at = text
        .rfind(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in text"));
    text[..at].matches('\n').count() + 1
}

/// The default with the fusion process's estimator tables replaced by `tables` (TOML text that
/// ends the fusion table).
fn with_estimators(tables: &str) -> String {
    let start = DEFAULT_TOML.find("[[process.estimator]]").unwrap();
    let end = DEFAULT_TOML.find("# ---- clients").unwrap();
    // The controller acts on an estimator named `complementary` (the default's is `mekf`).
    let clients =
        DEFAULT_TOML[end..].replacen("estimator = \"mekf\"", "estimator = \"complementary\"", 1);
    format!("{}{tables}\n{clients}", &DEFAULT_TOML[..start])
}

fn rejected(text: &str) -> ConfigError {
    match Config::parse(text, ORIGIN) {
        Ok(config) => panic!("accepted a bad configuration: {config:?}"),
        Err(err) => err,
    }
}

/// Checks every field of `err`, and that its one-line display carries the key and the value.
#[track_caller]
fn check(err: &ConfigError, line: Option<usize>, key: &str, value: &str, message: &str) {
    assert_eq!(err.origin, ORIGIN, "{err}");
    assert_eq!(err.line, line, "{err}");
    assert_eq!(err.key, key, "{err}");
    assert_eq!(err.value, value, "{err}");
    assert!(err.message.contains(message), "{err}");
    let shown = err.to_string();
    assert_eq!(shown.lines().count(), 1, "{shown}");
    let location = match line {
        Some(line) => format!("{ORIGIN}:{line}: "),
        None => format!("{ORIGIN}: "),
    };
    assert!(shown.starts_with(&location), "{shown}");
    assert!(shown.contains(&format!("{key} = {value}: ")), "{shown}");
}

#[test]
fn display_matches_the_documented_format() {
    let text = edit(
        "kind = \"climate\"\nrate_hz = 10.0",
        "kind = \"climate\"\nrate_hz = 0",
    );
    let err = rejected(&text);
    assert_eq!(
        err.to_string(),
        format!(
            "{ORIGIN}:{}: process[2] (climate).rate_hz = 0: rate must be a positive number of \
             hertz, from 0.001 to 100000",
            line_of(&text, "rate_hz = 0")
        )
    );
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("absent.toml");
    let err = Config::load(Some(&path)).unwrap_err();
    let shown_path = path.display().to_string();
    assert_eq!(err.origin, shown_path);
    assert_eq!(err.line, None);
    assert_eq!(err.key, "(file)");
    assert_eq!(err.value, shown_path);
    let io = std::fs::read_to_string(&path).unwrap_err().to_string();
    assert_eq!(err.message, io);
    assert_eq!(
        err.to_string(),
        format!("{shown_path}: (file) = {shown_path}: {io}")
    );
}

#[test]
fn file_that_is_not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("binary.toml");
    std::fs::write(&path, b"prefix = \"\xff\"\n").unwrap();
    let err = Config::load(Some(&path)).unwrap_err();
    assert_eq!(err.key, "(file)");
    assert_eq!(err.line, None);
}

#[test]
fn toml_syntax_error() {
    let text = edit("rate_hz = 50.0", "rate_hz = 50.0.0");
    let err = rejected(&text);
    let line = line_of(&text, "50.0.0");
    check(
        &err,
        Some(line),
        "(syntax)",
        "rate_hz = 50.0.0",
        "invalid float",
    );

    let text = edit("name = \"gnss\"", "name = \"gnss");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "name = \"gnss")),
        "(syntax)",
        "name = \"gnss",
        "string",
    );
}

#[test]
fn toml_duplicate_key_is_a_syntax_error_on_the_second_line() {
    let text = edit("rate_hz = 5.0\n", "rate_hz = 5.0\nrate_hz = 6.0\n");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "rate_hz = 6.0")),
        "(syntax)",
        "rate_hz = 6.0",
        "duplicate key",
    );
}

#[test]
fn unknown_key_in_a_process() {
    let text = edit("rate_hz = 5.0\n", "rate_hz = 5.0\ncolour = \"red\"\n");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "colour")),
        "process[4] (gnss).colour",
        "\"red\"",
        "unknown key",
    );
    assert!(err.message.contains("name, kind, rate_hz, source"), "{err}");
}

#[test]
fn key_of_another_kind_is_unknown() {
    // rate_hz means nothing to the logger, which only reacts to samples.
    let text = edit(
        "compression = \"zstd\"",
        "rate_hz = 10\ncompression = \"zstd\"",
    );
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "rate_hz = 10\n")),
        "process[8] (logger).rate_hz",
        "10",
        "unknown key in a process of kind logger",
    );
}

#[test]
fn unknown_key_at_the_top_level() {
    let text = edit(
        "log_dir = \"shmfusion-logs\"",
        "log_dir = \"shmfusion-logs\"\nlog_level = 3",
    );
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "log_level")),
        "log_level",
        "3",
        "unknown key",
    );
}

#[test]
fn unknown_key_in_the_complementary_table() {
    let text = edit("gyro_arw = 1.5961e-4", "gyro_arw = 1.5961e-4\nalpha = 0.98");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "alpha")),
        "process[5] (fusion).estimator[0] (complementary).alpha",
        "0.98",
        "name, kind, rate_hz, tau_s, accel_vrw, gyro_arw",
    );
}

#[test]
fn wrong_type() {
    let text = edit("rate_hz = 50.0", "rate_hz = \"fast\"");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "\"fast\"")),
        "process[1] (magnetometer).rate_hz",
        "\"fast\"",
        "expected a number, found a string",
    );
}

#[test]
fn wrong_type_of_other_keys() {
    let text = edit("chunk_size_bytes = 262144", "chunk_size_bytes = 1.5e6");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "1.5e6")),
        "process[8] (logger).chunk_size_bytes",
        "1.5e6",
        "expected an integer, found a float",
    );

    let text = edit("prefix = \"shmfusion\"", "prefix = true");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "prefix = true")),
        "prefix",
        "true",
        "expected a string",
    );

    let text = edit("estimator = \"mekf\"", "estimator = [\"mekf\"]");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "estimator = [")),
        "process[6] (controller).estimator",
        "[\"mekf\"]",
        "expected a string, found an array",
    );

    let text = with_estimators("estimator = 0.5\n");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "estimator = 0.5")),
        "process[5] (fusion).estimator",
        "0.5",
        "expected an array of tables ([[process.estimator]]), found a float",
    );
}

#[test]
fn process_that_is_not_an_array_of_tables() {
    let text = "prefix = \"p\"\nlog_dir = \"l\"\n\n[process]\nname = \"imu\"\n";
    let err = rejected(text);
    check(
        &err,
        Some(4),
        "process",
        "[process]",
        "expected an array of tables ([[process]]), found a table",
    );

    let text = "prefix = \"p\"\nlog_dir = \"l\"\nprocess = [1]\n";
    let err = rejected(text);
    check(&err, Some(3), "process[0]", "1", "expected a table");
}

#[test]
fn rate_that_is_zero_negative_nan_infinite_or_out_of_range() {
    // Issue 13: 1e-11, 1e-300 and 1e300 were accepted, and their periods overflowed.
    for bad in [
        "0", "0.0", "-200.0", "nan", "-nan", "inf", "+inf", "-inf", "1e-11", "1e-300", "1e300",
        "100001",
    ] {
        let text = edit(
            "rate_hz = 200.0\nsource",
            &format!("rate_hz = {bad}\nsource"),
        );
        let err = rejected(&text);
        check(
            &err,
            Some(line_of(&text, &format!("rate_hz = {bad}"))),
            "process[0] (imu).rate_hz",
            bad,
            "rate must be a positive number of hertz",
        );
    }
}

#[test]
fn rate_of_every_timed_kind_is_checked() {
    for (from, to, key) in [
        (
            "kind = \"controller\"\nrate_hz = 100.0",
            "kind = \"controller\"\nrate_hz = -1",
            "process[6] (controller).rate_hz",
        ),
        (
            "rate_hz = 1.0 ",
            "rate_hz = 0   ",
            "process[7] (health).rate_hz",
        ),
        (
            "kind = \"fusion\"\nrate_hz = 200.0",
            "kind = \"fusion\"\nrate_hz = inf",
            "process[5] (fusion).rate_hz",
        ),
    ] {
        let text = edit(from, to);
        let err = rejected(&text);
        let value = to.rsplit("= ").next().unwrap().trim();
        check(
            &err,
            Some(line_of(&text, to.lines().last().unwrap())),
            key,
            value,
            "rate must be a positive number of hertz",
        );
    }
}

#[test]
fn missing_rate_is_reported_at_the_process_header() {
    let text = edit("rate_hz = 5.0\n", "");
    let err = rejected(&text);
    let header = line_of(&text, "[[process]]\nname = \"gnss\"");
    check(
        &err,
        Some(header),
        "process[4] (gnss).rate_hz",
        MISSING,
        "required",
    );
}

#[test]
fn missing_required_keys() {
    let text = edit("prefix = \"shmfusion\"\n", "");
    check(&rejected(&text), None, "prefix", MISSING, "required");

    let text = edit("log_dir = \"shmfusion-logs\"\n", "");
    check(&rejected(&text), None, "log_dir", MISSING, "required");

    let text = edit("name = \"climate\"\n", "");
    let header = line_of(&text, "[[process]]\nkind = \"climate\"");
    check(
        &rejected(&text),
        Some(header),
        "process[2].name",
        MISSING,
        "required",
    );

    let text = edit("kind = \"climate\"\n", "");
    let header = line_of(&text, "[[process]]\nname = \"climate\"");
    check(
        &rejected(&text),
        Some(header),
        "process[2] (climate).kind",
        MISSING,
        "required",
    );

    let text = edit("estimator = \"mekf\"", "");
    let header = line_of(&text, "[[process]]\nname = \"controller\"");
    check(
        &rejected(&text),
        Some(header),
        "process[6] (controller).estimator",
        MISSING,
        "required",
    );
}

#[test]
fn missing_source() {
    let text = edit("rate_hz = 5.0\nsource = \"sim\"", "rate_hz = 5.0");
    let header = line_of(&text, "[[process]]\nname = \"gnss\"");
    check(
        &rejected(&text),
        Some(header),
        "process[4] (gnss).source",
        MISSING,
        "required",
    );
}

#[test]
fn empty_log_dir() {
    let text = edit("log_dir = \"shmfusion-logs\"", "log_dir = \"\"");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "log_dir")),
        "log_dir",
        "\"\"",
        "must not be empty",
    );
}

#[test]
fn duplicate_process_name() {
    let text = edit("name = \"magnetometer\"", "name = \"imu\"");
    let err = rejected(&text);
    let first = line_of(&text, "name = \"imu\"");
    let second = last_line_of(&text, "name = \"imu\"");
    assert!(second > first);
    check(
        &err,
        Some(second),
        "process[1] (imu).name",
        "\"imu\"",
        &format!("duplicate process name `imu` (first defined at line {first})"),
    );
}

#[test]
fn unknown_kind() {
    let text = edit("kind = \"climate\"", "kind = \"barometer\"");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "barometer")),
        "process[2] (climate).kind",
        "\"barometer\"",
        "unknown kind `barometer` (expected one of imu, magnetometer, climate",
    );
}

#[test]
fn unknown_source() {
    let text = edit(
        "rate_hz = 5.0\nsource = \"sim\"",
        "rate_hz = 5.0\nsource = \"radio\"",
    );
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "\"radio\"")),
        "process[4] (gnss).source",
        "\"radio\"",
        "unknown source `radio` (expected sim, replay, serial, i2c)",
    );
}

#[test]
fn estimator_naming_no_estimator() {
    for (bad, shown) in [
        ("fuson", "\"fuson\""),
        ("fusion", "\"fusion\""),
        ("imu", "\"imu\""),
    ] {
        let text = edit("estimator = \"mekf\"", &format!("estimator = \"{bad}\""));
        let err = rejected(&text);
        check(
            &err,
            Some(line_of(&text, &format!("estimator = {shown}"))),
            "process[6] (controller).estimator",
            shown,
            &format!(
                "`{bad}` is not an estimator of any fusion process \
                 (they are: complementary, mekf, gravity_kf, lns, error_state)"
            ),
        );
    }
}

#[test]
fn estimator_may_point_forward() {
    let text = r#"
        prefix = "p"
        log_dir = "l"
        [[process]]
        name = "c"
        kind = "controller"
        rate_hz = 50
        estimator = "e"
        [[process]]
        name = "f"
        kind = "fusion"
        rate_hz = 100
        [[process.estimator]]
        name = "e"
        kind = "complementary"
        tau_s = 0.3
    "#;
    assert!(Config::parse(text, ORIGIN).is_ok());
}

#[test]
fn fusion_without_estimators() {
    let text = with_estimators("");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "kind = \"fusion\"") - 2),
        "process[5] (fusion).estimator",
        MISSING,
        "at least one [[process.estimator]] table",
    );
    let text = with_estimators("estimator = []\n");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "estimator = []")),
        "process[5] (fusion).estimator",
        "[]",
        "at least one [[process.estimator]] table",
    );
}

#[test]
fn estimator_errors_name_the_estimator() {
    let table = |body: &str| {
        with_estimators(&format!(
            "[[process.estimator]]\nname = \"complementary\"\ntau_s = 0.5\n{body}"
        ))
    };
    let key = |k: &str| format!("{C}{k}");
    let cases = [
        (
            table("kind = \"kalman\"\n"),
            "kind = \"kalman",
            key("kind"),
            "\"kalman\"",
            "unknown estimator kind `kalman` (expected one of complementary, gravity_kf, lns, error_state, mekf)",
        ),
        (
            table("kind = \"complementary\"\nrate_hz = 0\n"),
            "rate_hz = 0",
            key("rate_hz"),
            "0",
            "rate must be a positive number of hertz",
        ),
        (
            table("kind = \"complementary\"\nrate_hz = 400\n"),
            "rate_hz = 400",
            key("rate_hz"),
            "400",
            "cannot run faster than its fusion process (200 Hz)",
        ),
        (
            table("kind = \"complementary\"\nalpha = 1\n"),
            "alpha",
            key("alpha"),
            "1",
            "unknown key in a complementary estimator",
        ),
        (
            table("\n"),
            "[[process.estimator]]",
            key("kind"),
            MISSING,
            "required for every estimator",
        ),
    ];
    for (text, at, key, value, message) in cases {
        let err = rejected(&text);
        check(&err, Some(line_of(&text, at)), &key, value, message);
    }
    let text = with_estimators("[[process.estimator]]\nname = \"a b\"\nkind = \"complementary\"\n");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "\"a b\"")),
        "process[5] (fusion).estimator[0].name",
        "\"a b\"",
        "estimator name must be 1 to 32 characters",
    );
}

#[test]
fn estimator_names_are_unique_across_the_file() {
    let one =
        "[[process.estimator]]\nname = \"complementary\"\nkind = \"complementary\"\ntau_s = 0.5\n";
    let text = with_estimators(&format!("{one}{one}"));
    let err = rejected(&text);
    check(
        &err,
        Some(last_line_of(&text, "name = \"complementary\"")),
        "process[5] (fusion).estimator[1] (complementary).name",
        "\"complementary\"",
        &format!(
            "duplicate estimator name `complementary` (first defined at line {})",
            line_of(&text, "name = \"complementary\"")
        ),
    );
}

#[test]
fn estimator_rate_defaults_to_the_process_rate() {
    let text = with_estimators(
        "[[process.estimator]]\nname = \"complementary\"\nkind = \"complementary\"\ntau_s = 0.5\n",
    );
    let config = Config::parse(&text, ORIGIN).unwrap();
    let (_, estimator) = config.estimator("complementary").unwrap();
    assert_eq!(estimator.rate_hz, 200.0);
}

#[test]
fn complementary_time_constant_not_positive() {
    for bad in ["0.0", "-0.5", "nan"] {
        let text = edit(
            "kind = \"complementary\"\n",
            &format!("kind = \"complementary\"\ntau_s = {bad}\n"),
        );
        let err = rejected(&text);
        check(
            &err,
            Some(line_of(&text, "tau_s =")),
            "process[5] (fusion).estimator[0] (complementary).tau_s",
            bad,
            "time constant must be a positive number of seconds",
        );
    }
}

#[test]
fn complementary_with_neither_form() {
    // Only one noise figure: the other is named as missing, at the table header.
    let text = edit("gyro_arw = 1.5961e-4", "");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "[[process.estimator]]")),
        "process[5] (fusion).estimator[0] (complementary).gyro_arw",
        MISSING,
        "give tau_s, or both accel_vrw and gyro_arw",
    );

    let text = edit("accel_vrw = 9.81e-4", "");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "[[process.estimator]]")),
        "process[5] (fusion).estimator[0] (complementary).accel_vrw",
        MISSING,
        "give tau_s",
    );

    // An empty table: tau_s is the simplest fix, so it is the one named.
    let text = edit("accel_vrw = 9.81e-4", "").replace("gyro_arw = 1.5961e-4", "");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "[[process.estimator]]")),
        "process[5] (fusion).estimator[0] (complementary).tau_s",
        MISSING,
        "give tau_s",
    );
}

#[test]
fn complementary_noise_figures_not_positive() {
    let text = edit("accel_vrw = 9.81e-4", "accel_vrw = 0");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "accel_vrw")),
        "process[5] (fusion).estimator[0] (complementary).accel_vrw",
        "0",
        "noise figure must be a positive number",
    );

    let text = edit("gyro_arw = 1.5961e-4", "gyro_arw = -1.5961e-4");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "gyro_arw")),
        "process[5] (fusion).estimator[0] (complementary).gyro_arw",
        "-1.5961e-4",
        "noise figure must be a positive number",
    );
}

#[test]
fn complementary_explicit_time_constant_wins() {
    let text = edit(
        "kind = \"complementary\"\n",
        "kind = \"complementary\"\ntau_s = 0.25\n",
    );
    let config = Config::parse(&text, ORIGIN).unwrap();
    let (_, estimator) = config.estimator("complementary").unwrap();
    let shmfusion_config::EstimatorMethod::Complementary(c) = &estimator.method else {
        panic!("complementary is complementary");
    };
    assert_eq!(c.tau_s(9.80665), 0.25);
}

#[test]
fn bad_prefix() {
    let long = "p".repeat(33);
    for bad in ["shm fusion", "shm/fusion", "", "é", long.as_str()] {
        let text = edit("prefix = \"shmfusion\"", &format!("prefix = \"{bad}\""));
        let err = rejected(&text);
        let value = format!("\"{bad}\"");
        let value = if value.chars().count() > 60 {
            format!("{}...", value.chars().take(60).collect::<String>())
        } else {
            value
        };
        check(
            &err,
            Some(line_of(&text, "prefix = ")),
            "prefix",
            &value,
            "prefix must be 1 to 32 characters of A-Z, a-z, 0-9, '_' or '-'",
        );
    }
    let ok = edit(
        "prefix = \"shmfusion\"",
        &format!("prefix = \"{}\"", "A-z_9".repeat(6)),
    );
    assert!(Config::parse(&ok, ORIGIN).is_ok());
}

#[test]
fn bad_process_name() {
    let text = edit("name = \"gnss\"", "name = \"gnss.1\"");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "gnss.1")),
        "process[4].name",
        "\"gnss.1\"",
        "process name must be 1 to 32 characters",
    );
}

#[test]
fn no_processes() {
    let top = "prefix = \"p\"\nlog_dir = \"l\"\n";
    check(
        &rejected(top),
        None,
        "process",
        MISSING,
        "at least one [[process]]",
    );

    let text = format!("{top}process = []\n");
    check(
        &rejected(&text),
        Some(3),
        "process",
        "[]",
        "at least one [[process]]",
    );
}

#[test]
fn health_stale_after_periods_not_positive() {
    let text = edit("stale_after_periods = 3.0", "stale_after_periods = 0");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "stale_after_periods")),
        "process[7] (health).stale_after_periods",
        "0",
        "must be a positive number of periods",
    );
}

#[test]
fn logger_unknown_compression() {
    let text = edit("compression = \"zstd\"", "compression = \"gzip\"");
    let err = rejected(&text);
    check(
        &err,
        Some(line_of(&text, "gzip")),
        "process[8] (logger).compression",
        "\"gzip\"",
        "unknown compression `gzip` (expected zstd, lz4 or none)",
    );
}

#[test]
fn logger_chunk_too_small() {
    for bad in ["1023", "0", "-4096"] {
        let text = edit(
            "chunk_size_bytes = 262144",
            &format!("chunk_size_bytes = {bad}"),
        );
        let err = rejected(&text);
        check(
            &err,
            Some(line_of(&text, "chunk_size_bytes")),
            "process[8] (logger).chunk_size_bytes",
            bad,
            "chunk size must be from 1024 bytes",
        );
    }
    let text = edit("chunk_size_bytes = 262144", "chunk_size_bytes = 1024");
    assert!(Config::parse(&text, ORIGIN).is_ok());
}

#[test]
fn errors_inside_inline_tables_carry_lines() {
    let text = "prefix = \"p\"\nlog_dir = \"l\"\nprocess = [\n  { name = \"a\", kind = \"imu\", rate_hz = 0, source = \"sim\" },\n]\n";
    let err = rejected(text);
    check(&err, Some(4), "process[0] (a).rate_hz", "0", "rate must be");
}

#[test]
fn kalman_estimator_settings_are_checked() {
    let table = |kind: &str, body: &str| {
        with_estimators(&format!(
            "[[process.estimator]]\nname = \"k\"\nkind = \"{kind}\"\n{body}"
        ))
    };
    let key = |k: &str| format!("process[5] (fusion).estimator[0] (k).{k}");
    for kind in ["gravity_kf", "lns", "error_state"] {
        let text = table(kind, "gyro_noise = -1\n");
        check(
            &rejected(&text),
            Some(line_of(&text, "gyro_noise = -1")),
            &key("gyro_noise"),
            "-1",
            "noise figure must be a positive number",
        );
        let text = table(kind, "tau_s = 1\n");
        check(
            &rejected(&text),
            Some(line_of(&text, "tau_s = 1")),
            &key("tau_s"),
            "1",
            "unknown key in a",
        );
    }
    let text = table("error_state", "magnetic_declination_rad = 4\n");
    check(
        &rejected(&text),
        Some(line_of(&text, "magnetic_declination_rad = 4")),
        &key("magnetic_declination_rad"),
        "4",
        "declination must be within ±π rad",
    );
    let text = table("lns", "gyro_noise = 2e-4\naccel_noise = 4e-3\n");
    let config = Config::parse(
        &text.replace("estimator = \"complementary\"", "estimator = \"k\""),
        ORIGIN,
    )
    .unwrap();
    let (_, k) = config.estimator("k").unwrap();
    assert_eq!(
        k.method,
        shmfusion_config::EstimatorMethod::Lns(shmfusion_config::LnsSettings {
            model: None,
            noise: shmfusion_config::NoiseSettings {
                gyro_noise: Some(2e-4),
                accel_noise: Some(4e-3),
            }
        })
    );
    assert_eq!(Config::parse(&config.to_toml(), ORIGIN).unwrap(), config);
}

#[test]
fn prefilter_tables_are_checked() {
    let with = |body: &str| {
        edit(
            "# ---- clients",
            &format!("[process.prefilter]\n{body}# ---- clients"),
        )
    };
    let key = |k: &str| format!("process[5] (fusion).prefilter.{k}");
    let cases = [
        (
            "speed = { kind = \"median\", faults = 1 }\n",
            "speed = {",
            key("speed"),
            "{ kind = \"median\", faults = 1 }",
            "unknown key in the prefilter table",
        ),
        (
            "gyro = { kind = \"mean\" }\n",
            "kind = \"mean\"",
            key("gyro.kind"),
            "\"mean\"",
            "unknown pre-filter kind `mean` (expected one of median, diagnostic, closest_pair)",
        ),
        (
            "gyro = { kind = \"median\", faults = 0 }\n",
            "faults = 0",
            key("gyro.faults"),
            "0",
            "faults must be 1 to 50",
        ),
        (
            "gyro = { kind = \"median\" }\n",
            "gyro = { kind = \"median\" }",
            key("gyro.faults"),
            MISSING,
            "required for a median pre-filter",
        ),
        (
            "range = { kind = \"diagnostic\", threshold = -1 }\n",
            "threshold = -1",
            key("range.threshold"),
            "-1",
            "threshold must be a positive number",
        ),
        (
            "range = { kind = \"diagnostic\", threshold = 1, extrapolation = \"cubic\" }\n",
            "\"cubic\"",
            key("range.extrapolation"),
            "\"cubic\"",
            "unknown extrapolation `cubic`",
        ),
        (
            "range = \"median\"\n",
            "range = \"median\"",
            key("range"),
            "\"median\"",
            "expected a table, found a string",
        ),
    ];
    for (body, at, key, value, message) in cases {
        let text = with(body);
        check(
            &rejected(&text),
            Some(line_of(&text, at)),
            &key,
            value,
            message,
        );
    }
    let text = with("accelerometer = { kind = \"median\", faults = 1 }\nmagnetometer = { kind = \"closest_pair\" }\n");
    let config = Config::parse(&text, ORIGIN).unwrap();
    let shmfusion_config::Role::Fusion(fusion) = &config.process("fusion").unwrap().role else {
        panic!("fusion is fusion");
    };
    assert_eq!(
        fusion.prefilter.accelerometer,
        Some(shmfusion_config::ChannelFilter::Median { faults: 1 })
    );
    assert_eq!(
        fusion.prefilter.magnetometer,
        Some(shmfusion_config::ChannelFilter::ClosestPair)
    );
    assert_eq!(Config::parse(&config.to_toml(), ORIGIN).unwrap(), config);
}

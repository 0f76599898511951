//! Issue 13's rows about outside input, each reproduced through the real programs: what the
//! table observed is now refused with `file:line: what` and exit status 2, or handled.

use std::path::{Path, PathBuf};
use std::process::Output;

use shmfusion_tests::fixtures::small_mcap_log;
use shmfusion_tests::sources::xio_file;
use shmfusion_tests::{run, write_config};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn replay(input: &Path, output: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "replay",
        "--input",
        input.to_str().unwrap(),
        "--output",
        output.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run("shmfusion", &args)
}

/// The summary `replay` prints: records, bad records, rows.
fn summary(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "replay failed: {}\n{}",
        text(&out.stderr),
        text(&out.stdout)
    );
    serde_json::from_str(text(&out.stdout).trim()).unwrap()
}

#[track_caller]
fn assert_refused(out: &Output, starts: &str, contains: &str) {
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(starts), "expected `{starts}` in: {stderr}");
    assert!(
        stderr.contains(contains),
        "expected `{contains}` in: {stderr}"
    );
}

/// The first `rows` data rows of x-io's recording, with `edit` applied to each row's time.
fn xio_excerpt(dir: &Path, name: &str, rows: usize, edit: impl Fn(usize, f64) -> f64) -> PathBuf {
    let whole = std::fs::read_to_string(xio_file()).unwrap();
    let mut lines = whole.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for (i, line) in lines.take(rows).enumerate() {
        let (t, rest) = line.split_once(',').unwrap();
        out.push_str(&format!("{},{rest}\n", edit(i, t.parse().unwrap())));
    }
    let path = dir.join(name);
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn a_corrupted_mcap_record_length_is_an_error_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let good = small_mcap_log(Some(mcap::Compression::Zstd));
    let log = dir.path().join("log.mcap");
    let out_csv = dir.path().join("out.csv");
    std::fs::write(&log, &good).unwrap();
    assert!(summary(&replay(&log, &out_csv, &[]))["records"].as_u64() > Some(70));
    // The header record's length claims 1 TiB: was rc 134, "memory allocation of
    // 1099511577089 bytes failed".
    let mut bad = good.clone();
    bad[9..17].copy_from_slice(&(1u64 << 40).to_le_bytes());
    std::fs::write(&log, &bad).unwrap();
    let out = replay(&log, &out_csv, &[]);
    assert_refused(
        &out,
        &format!("{}: ", log.display()),
        "not a readable MCAP file",
    );
    // A chunk's lengths: the first chunk record's (after the magic and the header record)
    // uncompressed and compressed sizes.
    let header_len = u64::from_le_bytes(good[9..17].try_into().unwrap()) as usize;
    let chunk = 17 + header_len;
    assert_eq!(good[chunk], 0x06, "a chunk follows the header");
    for field in [9 + 16, 9 + 36] {
        let mut bad = good.clone();
        bad[chunk + field..chunk + field + 8].copy_from_slice(&(u64::MAX - 1).to_le_bytes());
        std::fs::write(&log, &bad).unwrap();
        let out = replay(&log, &out_csv, &[]);
        assert!(
            matches!(out.status.code(), Some(0 | 2)),
            "{}",
            text(&out.stderr)
        );
    }
}

#[test]
fn a_timestamp_jumped_to_1e5_s_costs_one_row_not_50_million() {
    let dir = tempfile::tempdir().unwrap();
    let out_csv = dir.path().join("out.csv");
    let plain = xio_excerpt(dir.path(), "plain.csv", 1500, |_, t| t);
    let plain = summary(&replay(&plain, &out_csv, &[]));
    // Row 700 (line 702) stamped 1e5 s: was 50 M output rows, 3.9 GB.
    let jumped = xio_excerpt(dir.path(), "jumped.csv", 1500, |i, t| {
        if i == 700 {
            1e5
        } else {
            t
        }
    });
    let out = replay(&jumped, &out_csv, &[]);
    let stderr = text(&out.stderr);
    let jumped_summary = summary(&out);
    assert!(
        stderr.contains(&format!("{}:702: imu sample time 100000", jumped.display())),
        "{stderr}"
    );
    let rows = jumped_summary["rows"].as_u64().unwrap();
    let plain_rows = plain["rows"].as_u64().unwrap();
    assert!(
        rows <= plain_rows + 10 && rows + 10 >= plain_rows,
        "{rows} vs {plain_rows}"
    );
    // The recording itself jumps to 8e6 s at row 700 and goes on from there: was a run that
    // never ended; now the reading stops at the jump, naming it.
    let gap = xio_excerpt(dir.path(), "gap.csv", 1500, |i, t| {
        if i >= 700 {
            t + 8e6
        } else {
            t
        }
    });
    let out = replay(&gap, &out_csv, &[]);
    let stderr = text(&out.stderr);
    let gap_summary = summary(&out);
    assert!(stderr.contains("reading stops"), "{stderr}");
    assert!(gap_summary["rows"].as_u64().unwrap() < plain_rows);
}

#[test]
fn empty_garbage_or_wrong_input_is_refused_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let out_csv = dir.path().join("out.csv");
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    };
    // Each was exit 0 with 0 rows.
    let empty = write("empty.csv", b"");
    assert_refused(
        &replay(&empty, &out_csv, &[]),
        &format!("{}:1: ", empty.display()),
        "empty file",
    );
    let blank = write("blank.mcap", b"\n\n  \n");
    assert_refused(
        &replay(&blank, &out_csv, &[]),
        &format!("{}:1: ", blank.display()),
        "empty",
    );
    let garbage: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let binary = write("garbage.bin", &garbage);
    assert_refused(
        &replay(&binary, &out_csv, &[]),
        &format!("{}:1: ", binary.display()),
        "not a recording",
    );
    let words = write("notes.mcap", b"hello\nworld\n");
    assert_refused(
        &replay(&words, &out_csv, &[]),
        &format!("{}:1: ", words.display()),
        "`hello`",
    );
    // A stated format the content contradicts.
    let xio = xio_excerpt(dir.path(), "x.csv", 20, |_, t| t);
    let out = replay(&xio, &out_csv, &["--format", "mcap"]);
    assert_refused(
        &out,
        &format!("{}: ", xio.display()),
        "not a readable MCAP file",
    );
    let out = replay(&words, &out_csv, &["--format", "xio"]);
    assert_refused(
        &out,
        &format!("{}:1: ", words.display()),
        "not an x-io sensor CSV",
    );
    // Garbage after a right header: a few lines reported, then it stops.
    let mut text_bytes = std::fs::read(&xio).unwrap();
    text_bytes.truncate(text_bytes.iter().position(|&b| b == b'\n').unwrap() + 1);
    text_bytes.extend(b"x,y,z\n".repeat(100_000));
    let lines = write("lines.csv", &text_bytes);
    let out = replay(&lines, &out_csv, &[]);
    assert_refused(&out, &format!("{}:2: ", lines.display()), "expected 10");
    assert!(
        text(&out.stderr).lines().count() < 40,
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn the_simulators_own_csv_replays_without_format() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim.csv");
    let out = run(
        "shmfusion",
        &[
            "sim",
            "--duration",
            "3",
            "--seed",
            "2",
            "--output",
            sim.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Was 165 001 warnings, no rows, exit 0: it was read as x-io.
    let out = replay(&sim, &dir.path().join("out.csv"), &[]);
    let stderr = text(&out.stderr);
    let s = summary(&out);
    assert_eq!(s["bad_records"], 0, "{stderr}");
    assert!(s["rows"].as_u64().unwrap() > 100, "{s}");
    assert!(!stderr.contains("warning"), "{stderr}");
}

#[test]
fn allan_on_tiny_data_or_an_extreme_rate_does_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("tiny.csv");
    let mut body = String::from("time_s,x\n");
    let mut state = 0x1234_5678_u64;
    for i in 0..20_000 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        body.push_str(&format!("{},{:e}\n", i as f64 * 0.01, noise * 1e-160));
    }
    std::fs::write(&csv, body).unwrap();
    let input = csv.to_str().unwrap();
    // Both were rc 101, a panic in the SVD.
    for (rate, tau0) in [
        (None, 0.01),
        (Some("1e-300"), 1e300),
        (Some("1e300"), 1e-300),
    ] {
        let mut args = vec!["allan", "--input", input, "--column", "x", "--json"];
        if let Some(rate) = rate {
            args.extend(["--rate", rate]);
        }
        let out = run("shmfusion", &args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{rate:?}: {}",
            text(&out.stderr)
        );
        let fit: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        // White noise of σ = 1e-160/√12 per sample: N = σ·√τ0, in the data's tiny units.
        let n = fit["n"].as_f64().unwrap();
        let expected = 1e-160 / 12f64.sqrt() * f64::sqrt(tau0);
        assert!(
            (0.5..2.0).contains(&(n / expected)),
            "{rate:?}: N {n:e}, expected {expected:e}"
        );
    }
}

#[test]
fn numbers_from_the_command_line_are_checked() {
    // `--duration 1e300` overflowed the end time: chaos returned at once having done nothing.
    let out = run(
        "shmfusion",
        &[
            "chaos",
            "corrupt",
            "imu",
            "--duration",
            "1e300",
            "--prefix",
            "nobody",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("--duration 1e300"),
        "{}",
        text(&out.stderr)
    );
    let out = run(
        "shmfusion",
        &[
            "chaos", "flood", "imu", "--rate", "1e-300", "--prefix", "nobody",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        "shmfusion",
        &[
            "sim",
            "--duration",
            "1e300",
            "--output",
            dir.path().join("s.csv").to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let out = run(
        "shmfusion",
        &["up", "--duration", "1e300", "--prefix", "nobody"],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("at most 1e9"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn configurations_with_impossible_numbers_paths_or_counts_do_not_start() {
    let dir = tempfile::tempdir().unwrap();
    let head = "prefix = \"p\"\nlog_dir = \"logs\"\n\n";
    let sensor = |name: &str, rate: &str| {
        format!("[[process]]\nname = \"{name}\"\nkind = \"magnetometer\"\nrate_hz = {rate}\nsource = \"sim\"\n\n")
    };
    let health = "[[process]]\nname = \"health\"\nkind = \"health\"\nrate_hz = 1.0\n\n";
    let mut cases = Vec::new();
    // rate_hz 1e-11, 1e-300, 1e300: accepted, the period overflowed, the driver flooded.
    for rate in ["1e-11", "1e-300", "1e300"] {
        cases.push((
            format!("{head}{}", sensor("m", rate)),
            "rate_hz",
            "from 0.001 to 100000",
        ));
    }
    // A replay whose recording does not exist: accepted, the driver restart-looped.
    cases.push((
        format!(
            "{head}[[process]]\nname = \"imu\"\nkind = \"imu\"\nrate_hz = 100.0\nsource = \"replay\"\n\
             [process.replay]\npath = \"no/such.csv\"\nformat = \"xio\"\n"
        ),
        "path = ",
        "cannot read the recording",
    ));
    // 17 publishers for one health monitor: accepted, health watched the first 16.
    let many: String = (0..17).map(|i| sensor(&format!("m{i}"), "10")).collect();
    cases.push((
        format!("{head}{health}{many}"),
        "name = \"m16\"",
        "at most 16",
    ));
    for (i, (config, needle, message)) in cases.iter().enumerate() {
        let path = write_config(dir.path(), &format!("c{i}.toml"), config);
        let line = config[..config.find(needle).unwrap()].matches('\n').count() + 1;
        let out = run(
            "shmfusion",
            &["up", "--config", path.to_str().unwrap(), "--duration", "1"],
        );
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{config}\n{stderr}");
        assert!(
            stderr.contains(&format!("{}:{line}: ", path.display())),
            "{config}\n{stderr}"
        );
        assert!(stderr.contains(message), "{config}\n{stderr}");
    }
}

//! `shmfusion bench` on a short run: it exits cleanly, its JSON has every field of the issue's
//! shape, the raw baseline ran in both modes, the counts match the configured rates (loose
//! bounds: the machine is shared), and nothing is left in shared memory. No latency figure is
//! judged here: those are the benchmark's output, not its behaviour.

use serde_json::Value;
use shmfusion_tests::{leftovers, run, unique_prefix};

const DURATION_S: f64 = 2.0;
const BASELINE_S: f64 = 0.5;
const IMU_RATE_HZ: f64 = 200.0;

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

fn quantiles(v: &Value, what: &str) {
    for key in ["p50", "p99", "p999", "max", "count"] {
        assert!(v[key].is_u64(), "{what}.{key} missing: {v}");
    }
    assert!(v["p50"].as_u64() <= v["p99"].as_u64(), "{what}: {v}");
}

#[test]
fn a_short_bench_run_reports_every_figure_and_cleans_up() {
    let prefix = unique_prefix("bench");
    let dir = tempfile::tempdir().unwrap();
    let json_path = dir.path().join("report.json");
    let plot_path = dir.path().join("cdf.svg");
    let out = run(
        "shmfusion",
        &[
            "bench",
            "--duration",
            &DURATION_S.to_string(),
            "--baseline-secs",
            &BASELINE_S.to_string(),
            "--scale-secs",
            "0.5",
            "--scale-sizes",
            "1,2",
            "--prefix",
            &prefix,
            "--log-dir",
            dir.path().join("logs").to_str().unwrap(),
            "--json",
            json_path.to_str().unwrap(),
            "--plot",
            plot_path.to_str().unwrap(),
            "--check",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // With --check the status says whether every target was met (which this short debug run
    // on a shared machine need not): 0 if so, 1 if not, nothing else.
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(&json_path)
            .unwrap_or_else(|e| panic!("no report ({e}): {:?}\n{stderr}", out.status)),
    )
    .unwrap();
    let met = report["all_targets_met"].as_bool().unwrap();
    assert_eq!(
        out.status.code(),
        Some(if met { 0 } else { 1 }),
        "bench --check: all targets met = {met}: {:?}\n{stderr}",
        out.status
    );
    assert!(
        stdout.contains("raw iceoryx2 one-way hop") && stdout.contains("targets"),
        "{stdout}"
    );
    assert!(std::fs::read_to_string(&plot_path)
        .unwrap()
        .starts_with("<svg"));

    assert!(report["machine"].is_object());
    let missed = report["targets"]
        .as_array()
        .unwrap()
        .iter()
        .any(|t| t["met"] == false);
    assert_eq!(missed, !met, "{}", report["targets"]);

    // The raw baseline ran in both modes, before and after: one one-way hop per ping.
    for mode in ["event_hop_ns", "spin_hop_ns"] {
        let b = &report["baseline"][mode];
        quantiles(b, mode);
        for when in ["before", "after"] {
            let count = number(&b[when], "count");
            let pings = (BASELINE_S * IMU_RATE_HZ).ceil();
            assert!(
                count >= 0.9 * pings && count <= pings,
                "{mode}.{when}: {count}"
            );
        }
    }
    assert_eq!(report["baseline"]["lost_pings"], 0);

    // Every subscriber of the pipeline reported its hops; counts follow the publishers' rates.
    let hops = report["hops"].as_array().unwrap();
    for hop in hops {
        for key in [
            "from", "to", "mode", "p50_ns", "p99_ns", "p999_ns", "max_ns", "count", "gaps",
        ] {
            assert!(!hop[key].is_null(), "hop without `{key}`: {hop}");
        }
        assert_eq!(hop["mode"], "event");
        assert_eq!(hop["gaps"], 0, "{hop}");
    }
    let hop = |from: &str, to: &str| {
        hops.iter()
            .find(|h| h["from"] == from && h["to"] == to)
            .unwrap_or_else(|| panic!("no hop {from} → {to}"))
    };
    for (from, to) in [("imu", "fusion"), ("imu", "logger"), ("mekf", "controller")] {
        let h = hop(from, to);
        let (count, rate) = (number(h, "count"), number(h, "rate_hz"));
        // The drivers run about --duration (started last, stopped first); stalls of a loaded
        // machine are skipped, not bursted, so allow a wide margin below.
        assert!(
            count >= 0.4 * rate * DURATION_S && count <= 1.2 * rate * (DURATION_S + 2.0),
            "{from} → {to}: {count} at {rate} Hz"
        );
    }
    assert!(number(hop("imu", "fusion"), "p50_ratio_to_raw") > 0.0);

    // Fusion timing: ticks against the wall clock, every tick's jitter and every state's age.
    quantiles(&report["tick_jitter_ns"], "tick_jitter_ns");
    quantiles(&report["sample_to_estimate_ns"], "sample_to_estimate_ns");
    quantiles(&report["state_age_ns"], "state_age_ns");
    // The controller is woken by every state (trigger = "state"): a woken hop, and every
    // command it computed from a fresh state traces back to an IMU sample.
    quantiles(&report["sample_to_command_ns"], "sample_to_command_ns");
    assert!(number(&report["sample_to_command_ns"], "count") > 0.0);
    // The ages leave out only what was made after the IMU's last sample, while the pipeline
    // stopped (drivers first): a few ticks' worth, not the run.
    for ages in ["sample_to_estimate_ns", "sample_to_command_ns"] {
        let left_out = number(&report[ages], "after_last_sample");
        assert!(
            left_out < 0.05 * number(&report[ages], "count"),
            "{ages}: {}",
            report[ages]
        );
    }
    assert_eq!(hop("mekf", "controller")["reader"], "woken");
    assert_eq!(hop("imu", "logger")["reader"], "own schedule");
    let ticks = &report["ticks"];
    assert_eq!(
        number(&report["tick_jitter_ns"], "count"),
        number(ticks, "run")
    );
    assert_eq!(
        number(&report, "tick_drift"),
        number(ticks, "expected") - number(ticks, "run")
    );
    assert!(number(ticks, "run") >= 0.4 * 200.0 * DURATION_S, "{ticks}");

    // Every process of the default pipeline, measured from /proc.
    let processes = report["processes"].as_array().unwrap();
    // Every process of the default configuration but the live view (off).
    let expected = shmfusion_tests::running::processes_of(None, false);
    assert_eq!(processes.len(), expected.len(), "{processes:?}");
    for p in processes {
        assert!(p["name"].is_string(), "{p}");
        assert!(number(p, "cpu_percent") >= 0.0, "{p}");
        assert!(number(p, "max_rss_kib") > 0.0, "{p}");
    }

    // The scale series: every pairing, every sample due at every reader received.
    let scale = report["scale"].as_array().unwrap();
    let cells: Vec<(u64, u64)> = scale
        .iter()
        .map(|c| {
            (
                c["publishers"].as_u64().unwrap(),
                c["subscribers"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(cells, [(1, 1), (1, 2), (2, 1), (2, 2)]);
    for c in scale {
        let (expected, received) = (number(c, "expected"), number(c, "received"));
        let per_reader = expected / number(c, "subscribers");
        let nominal = number(c, "publishers") * IMU_RATE_HZ * 0.5;
        // Ticks a stalled publisher cannot catch up on are skipped, never doubled.
        assert!(
            per_reader <= nominal + 1.0 && per_reader >= 0.5 * nominal,
            "{c}"
        );
        assert_eq!(received, expected, "{c}");
        assert_eq!(number(c, "count"), received, "{c}");
        assert_eq!(c["gaps"], 0, "{c}");
    }
    assert!(!report["targets"].as_array().unwrap().is_empty());

    assert!(
        leftovers(&prefix).is_empty(),
        "left behind: {:?}",
        leftovers(&prefix)
    );
}

#[test]
fn bad_bench_arguments_are_refused_before_anything_starts() {
    let prefix = unique_prefix("benchbad");
    for (args, says) in [
        (vec!["--mode", "sleepy"], "sleepy"),
        (vec!["--plot", "cdf.gif"], "cdf.gif"),
        (vec!["--duration", "-1"], "--duration"),
        (vec!["--scale-sizes", "1,17"], "17"),
        (vec!["--realtime", "--mode", "spin"], "--realtime"),
    ] {
        let mut all = vec!["bench", "--prefix", &prefix];
        all.extend(args.iter());
        let out = run("shmfusion", &all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    assert!(leftovers(&prefix).is_empty());
}

/// Spin mode end to end on the runtime: a publisher that sends no wake-up events and a reader
/// that busy-polls still deliver every sample, in order.
#[test]
fn spin_mode_delivers_every_sample_without_wake_up_events() {
    let prefix = unique_prefix("spin");
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().to_str().unwrap();
    let common = [
        "--prefix",
        &prefix,
        "--publishers",
        "2",
        "--wait-mode",
        "spin",
        "--bench-out",
        out_dir,
    ];
    let reader = shmfusion_tests::Started::spawn(
        "shmfusion-scale",
        &[
            &["--role", "subscribe", "--name", "reader"][..],
            &common[..],
        ]
        .concat(),
    );
    let publisher = run(
        "shmfusion-scale",
        &[
            &[
                "--role",
                "publish",
                "--name",
                "writer",
                "--subscribers",
                "1",
            ][..],
            &["--rate", "100", "--duration", "0.5"][..],
            &common[..],
        ]
        .concat(),
    );
    assert!(
        publisher.status.success(),
        "{}",
        String::from_utf8_lossy(&publisher.stderr)
    );
    std::thread::sleep(std::time::Duration::from_millis(100));
    let reader = reader.stop();
    assert!(
        reader.status.success(),
        "{}",
        String::from_utf8_lossy(&reader.stderr)
    );

    let read = |name: &str| -> Value {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(format!("{name}.json"))).unwrap(),
        )
        .unwrap()
    };
    let (writer, reader) = (read("writer"), read("reader"));
    let published = writer["values"]["published"].as_u64().unwrap();
    assert!((50..=100).contains(&published), "{writer}");
    assert_eq!(reader["values"]["received"].as_u64(), Some(published));
    let series = reader["series"].as_array().unwrap();
    assert_eq!(series.len(), 2, "one hop series per channel");
    for s in series {
        assert_eq!(s["name"], "hop");
        assert_eq!(s["gaps"], 0, "{s}");
    }
    assert!(
        leftovers(&prefix).is_empty(),
        "left behind: {:?}",
        leftovers(&prefix)
    );
}

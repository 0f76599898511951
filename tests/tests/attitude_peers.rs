//! Attitude against the peers (issue 12, item 6): on randomised handheld-style motion the
//! estimator the default controller acts on beats imufusion (x-io's Fusion AHRS, default
//! settings) and Madgwick's filter (the `ahrs` package, default gain) in roll and in pitch RMS
//! after the first 15 s, in every case, smooth swings and swings with bursts of linear
//! acceleration alike.
//!
//! Each case is `shmfusion sim` on the `handheld` or `handheld-bursts` scenario (±35° roll, ±25°
//! pitch, ±150° yaw swings at 0.03–0.25 Hz drawn from the seed; bursts of 0.2–0.4 g), an
//! MPU-6050 and a magnetometer at 100 Hz (tests/configs/handheld.toml), written as an x-io CSV;
//! every filter reads that same file: ours through `shmfusion replay --format xio`, the peers
//! through tests/scripts/peer_attitude.py. The truth is the simulator's own CSV.
//!
//! The Python packages must be there in CI (`.ci/run` installs them); elsewhere the test is
//! skipped, loudly, when one is missing.

use std::collections::BTreeMap;
use std::path::Path;

use shmfusion_config::{Config, Role};
use shmfusion_tests::run;

const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/handheld.toml");
const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];
const SCENARIOS: [&str; 2] = ["handheld", "handheld-bursts"];
const DURATION_S: f64 = 90.0;
/// The filters' start-up is not judged.
const SETTLE_S: f64 = 15.0;

/// A CSV with a header: column index by name, and the rows' fields.
fn read_csv(path: &Path) -> (BTreeMap<String, usize>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .enumerate()
        .map(|(i, c)| (c.to_string(), i))
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn number(field: &str) -> f64 {
    field
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {field:?}"))
}

/// Roll and pitch series, degrees, by time.
type Series = Vec<(f64, f64, f64)>;

/// The truth at every IMU sample of a simulator CSV.
fn truth(path: &Path) -> Series {
    let (columns, rows) = read_csv(path);
    let [t, channel, roll, pitch] =
        ["t_ns", "channel", "true_roll_rad", "true_pitch_rad"].map(|c| columns[c]);
    rows.iter()
        .filter(|r| r[channel] == "imu")
        .map(|r| {
            (
                number(&r[t]) * 1e-9,
                number(&r[roll]).to_degrees(),
                number(&r[pitch]).to_degrees(),
            )
        })
        .collect()
}

/// Roll and pitch RMS after `SETTLE_S` of `estimate` against `truth`, degrees: each truth
/// sample against the first estimate at or after its time.
fn rms(estimate: &Series, truth: &Series) -> (f64, f64) {
    let (mut roll, mut pitch, mut n) = (0.0, 0.0, 0.0);
    for &(t, true_roll, true_pitch) in truth.iter().filter(|s| s.0 >= SETTLE_S) {
        let at = estimate
            .partition_point(|e| e.0 < t - 1e-9)
            .min(estimate.len() - 1);
        let wrapped = (estimate[at].1 - true_roll + 540.0).rem_euclid(360.0) - 180.0;
        roll += wrapped * wrapped;
        pitch += (estimate[at].2 - true_pitch).powi(2);
        n += 1.0;
    }
    ((roll / n).sqrt(), (pitch / n).sqrt())
}

/// The default controller's estimator, which the test configuration must run as configured.
fn controllers_estimator() -> String {
    let default = Config::load(None).unwrap();
    let name = default
        .processes
        .iter()
        .find_map(|p| match &p.role {
            Role::Controller(c) => Some(c.estimator.clone()),
            _ => None,
        })
        .expect("the default has a controller");
    let ours = Config::load(Some(Path::new(CONFIG))).unwrap();
    let (_, in_default) = default.estimator(&name).unwrap();
    let (_, in_test) = ours
        .estimator(&name)
        .unwrap_or_else(|| panic!("{CONFIG} must run the controller's estimator `{name}`"));
    assert_eq!(
        in_default.method, in_test.method,
        "{CONFIG} must run `{name}` with the default's settings"
    );
    name
}

#[test]
fn the_controllers_estimator_beats_imufusion_and_madgwick_on_handheld_motion() {
    let name = controllers_estimator();
    if !shmfusion_tests::python::has_module("imufusion")
        || !shmfusion_tests::python::has_module("ahrs")
    {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/peer_attitude.py"
    ));
    let mut report = String::new();
    let mut losses = Vec::new();
    for scenario in SCENARIOS {
        for seed in SEEDS {
            let case = format!("{scenario} seed {seed}");
            let path = |what: &str| dir.path().join(format!("{scenario}-{seed}-{what}.csv"));
            let (sim, xio, ours, peers) = (path("sim"), path("xio"), path("ours"), path("peers"));
            let duration = DURATION_S.to_string();
            let seed_arg = seed.to_string();
            for args in [
                vec![
                    "sim",
                    "--config",
                    CONFIG,
                    "--scenario",
                    scenario,
                    "--seed",
                    &seed_arg,
                    "--duration",
                    &duration,
                    "--output",
                    sim.to_str().unwrap(),
                    "--xio",
                    xio.to_str().unwrap(),
                ],
                vec![
                    "replay",
                    "--input",
                    xio.to_str().unwrap(),
                    "--format",
                    "xio",
                    "--config",
                    CONFIG,
                    "--output",
                    ours.to_str().unwrap(),
                ],
            ] {
                let out = run("shmfusion", &args);
                assert!(
                    out.status.success(),
                    "{case}: shmfusion {}: {}",
                    args[0],
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            shmfusion_tests::python::run_script(script, &[&xio, &peers]);

            let truth = truth(&sim);
            let (columns, rows) = read_csv(&ours);
            let [t, estimator, roll, pitch] =
                ["t_s", "estimator", "roll_deg", "pitch_deg"].map(|c| columns[c]);
            let mine: Series = rows
                .iter()
                .filter(|r| r[estimator] == name)
                .map(|r| (number(&r[t]), number(&r[roll]), number(&r[pitch])))
                .collect();
            assert!(!mine.is_empty(), "{case}: no output of `{name}`");
            let (columns, rows) = read_csv(&peers);
            let peer = |prefix: &str| -> Series {
                let [roll, pitch] = [format!("{prefix}_roll_deg"), format!("{prefix}_pitch_deg")]
                    .map(|c| columns[&c]);
                rows.iter()
                    .map(|r| (number(&r[0]), number(&r[roll]), number(&r[pitch])))
                    .collect()
            };
            let ours_rms = rms(&mine, &truth);
            report += &format!("{case}: {name} {:.3}°/{:.3}°", ours_rms.0, ours_rms.1);
            for peer_name in ["imufusion", "madgwick"] {
                let theirs = rms(&peer(peer_name), &truth);
                report += &format!(", {peer_name} {:.3}°/{:.3}°", theirs.0, theirs.1);
                if ours_rms.0 >= theirs.0 || ours_rms.1 >= theirs.1 {
                    losses.push(format!("{case} against {peer_name}"));
                }
            }
            report += " (roll/pitch RMS)\n";
        }
    }
    eprint!("{report}");
    assert!(losses.is_empty(), "lost {losses:?}:\n{report}");
}

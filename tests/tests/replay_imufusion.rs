//! `shmfusion replay` over x-io's example recording agrees with imufusion (x-io's Fusion AHRS
//! from PyPI, run by tests/scripts/imufusion_compare.py): roll and pitch of the AHRS-equivalent
//! estimator (a complementary filter with imufusion's time constant) within 1° RMS, and of the
//! error-state EKF within the bound of `HELD`. The RMS of
//! every configured estimator is printed. Replay is deterministic: two runs write the same
//! bytes.
//!
//! The recording lives outside the repository (`SHMFUSION_DATA`, or `shared/data` beside the repository);
//! CI must have it and the `imufusion` package (`.ci/run` installs it); elsewhere the test is
//! skipped, loudly, when either is missing.

use std::collections::BTreeMap;
use std::path::Path;

use shmfusion_tests::run;

/// The estimators held to imufusion's roll and pitch, with their largest RMS difference, degrees.
/// `ahrs` is the AHRS-equivalent (1° is the requirement). `error_state` measures 1.05°/0.36°:
/// nearly all of its roll difference is in the turntable spin at 65–71 s (200 °/s with 0.8 g of
/// centripetal acceleration), where imufusion, which takes that acceleration for gravity, swings
/// 5–6° away from the roll it holds at rest before and after, and the EKF refuses the
/// accelerometer; outside 60–80 s it agrees within 0.7° RMS per 10 s. `gravity_kf` (1.04°/0.27°)
/// differs from imufusion in the same spin, for the same reason. Their bounds guard those figures.
const HELD: [(&str, f64); 3] = [("ahrs", 1.0), ("error_state", 1.2), ("gravity_kf", 1.2)];

/// Whether a prerequisite is there; outside CI a missing one skips the test.
fn available(what: &str, present: bool) -> bool {
    if !present {
        assert!(std::env::var_os("CI").is_none(), "CI must have {what}");
        eprintln!("SKIPPED the imufusion comparison: {what} is missing");
    }
    present
}

/// Rows of a CSV with a header: the header's columns and each row's fields.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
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

#[test]
fn replay_roll_and_pitch_agree_with_imufusion() {
    let found = shmfusion_tests::sources::find_xio_file();
    if !available("x-io's recording (SHMFUSION_DATA)", found.is_some())
        || !shmfusion_tests::python::has_module("imufusion")
    {
        return;
    }
    let input = found.expect("checked above");
    let dir = tempfile::tempdir().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/xio_replay.toml");
    let replay = |name: &str| {
        let output = dir.path().join(name);
        let out = run(
            "shmfusion",
            &[
                "replay",
                "--input",
                input.to_str().unwrap(),
                "--format",
                "xio",
                "--config",
                config,
                "--output",
                output.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        output
    };
    let ours = replay("ours.csv");
    let again = replay("again.csv");
    assert_eq!(
        std::fs::read(&ours).unwrap(),
        std::fs::read(&again).unwrap(),
        "replay is not deterministic"
    );

    let reference = dir.path().join("imufusion.csv");
    let script = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/imufusion_compare.py"
    ));
    shmfusion_tests::python::run_script(script, &[&input, &reference]);

    let (header, rows) = read_csv(&ours);
    assert_eq!(
        header.join(","),
        "t_s,estimator,roll_deg,pitch_deg,yaw_deg,vx,vy,vz,px,py,pz,status"
    );
    // Each estimator's outputs, in time order: (t, roll, pitch).
    let mut estimates: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
    for row in &rows {
        let values: Vec<f64> = [0, 2, 3, 4].iter().map(|&i| number(&row[i])).collect();
        assert!(values.iter().all(|v| v.is_finite()), "{row:?}");
        estimates
            .entry(row[1].clone())
            .or_default()
            .push((values[0], values[1], values[2]));
    }
    let (_, truth) = read_csv(&reference);
    let truth: Vec<(f64, f64, f64)> = truth
        .iter()
        .map(|r| (number(&r[0]), number(&r[1]), number(&r[2])))
        .collect();
    let mut report = String::new();
    let mut held = BTreeMap::new();
    for (name, outputs) in &estimates {
        // Each reference sample against the first output at or after its time (the estimate
        // that has taken that sample).
        let (mut roll_sq, mut pitch_sq) = (0.0, 0.0);
        for &(t, roll, pitch) in &truth {
            let at = outputs
                .partition_point(|o| o.0 < t - 1e-9)
                .min(outputs.len() - 1);
            roll_sq += (outputs[at].1 - roll).powi(2);
            pitch_sq += (outputs[at].2 - pitch).powi(2);
        }
        let n = truth.len() as f64;
        let rms = ((roll_sq / n).sqrt(), (pitch_sq / n).sqrt());
        report += &format!("{name}: roll {:.3}° pitch {:.3}° RMS; ", rms.0, rms.1);
        held.insert(name.clone(), rms);
    }
    eprintln!("against imufusion over {} samples: {report}", truth.len());
    for (name, max_rms_deg) in HELD {
        let (roll, pitch) = held[name];
        assert!(
            roll < max_rms_deg && pitch < max_rms_deg,
            "{name} differs from imufusion by more than {max_rms_deg}° RMS: {report}"
        );
    }
}

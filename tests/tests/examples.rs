//! Every configuration in `config/examples/` runs (issue 13: the x-io replay example fused
//! nothing, every IMU sample refused for its NaN temperature): each goes through
//! `shmfusion up --duration 3` with its own prefix, and every estimator it configures must
//! publish fused states, as its MCAP log shows.

use std::path::{Path, PathBuf};

use shmfusion_config::Config;
use shmfusion_tests::sources::find_xio_file;
use shmfusion_tests::{leftovers, read_log, run, unique_prefix};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .join("config/examples")
}

/// The example `name` copied into `dir` with the files beside it, so that its relative paths
/// resolve as in `config/examples`; a recording the example names is taken from where the
/// tests find x-io's data when the checkout is not beside `shared/` (a worktree elsewhere).
fn prepare(name: &Path, dir: &Path) -> PathBuf {
    for entry in std::fs::read_dir(examples()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    let copy = dir.join(name.file_name().unwrap());
    let text = std::fs::read_to_string(name).unwrap();
    let written = "../../../shared/data/xio-fusion/sensor_data.csv";
    if text.contains(written) {
        let beside = examples().join(written);
        let recording = if beside.is_file() {
            beside
        } else {
            find_xio_file().expect("x-io's recording (set SHMFUSION_DATA)")
        };
        let text = text.replace(written, recording.to_str().unwrap());
        std::fs::write(&copy, text).unwrap();
    }
    copy
}

#[test]
fn every_example_runs_and_each_estimator_publishes() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(examples())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 2, "{names:?}");
    for name in &names {
        let dir = tempfile::tempdir().unwrap();
        let config = prepare(name, dir.path());
        let estimators: Vec<String> = Config::load(Some(&config))
            .unwrap_or_else(|e| panic!("{e}"))
            .estimators()
            .map(|(_, _, e)| e.name.clone())
            .collect();
        assert!(!estimators.is_empty(), "{}", name.display());
        let prefix = unique_prefix("ex");
        let logs = dir.path().join("logs");
        let out = run(
            "shmfusion",
            &[
                "up",
                "--config",
                config.to_str().unwrap(),
                "--duration",
                "3",
                "--prefix",
                &prefix,
                "--log-dir",
                logs.to_str().unwrap(),
            ],
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{}: {stderr}", name.display());
        assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
        let mcap = stdout
            .lines()
            .find(|l| l.ends_with(".mcap"))
            .unwrap_or_else(|| panic!("{}: no log printed: {stdout}\n{stderr}", name.display()));
        // What each estimator published, from the fusion daemons' reports in the run summary
        // (an example made for `sim` and `eval` has no logger).
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(Path::new(mcap).with_extension("summary.json")).unwrap(),
        )
        .unwrap();
        let published = |estimator: &str| -> u64 {
            summary["processes"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|p| p["report"]["estimators"].as_array())
                .flatten()
                .filter(|e| e["estimator"] == estimator)
                .filter_map(|e| e["published"].as_u64())
                .sum()
        };
        for estimator in &estimators {
            let states = published(estimator);
            assert!(
                states > 10,
                "{}: estimator `{estimator}` published {states} states: {summary}",
                name.display(),
            );
        }
        if Path::new(mcap).exists() {
            // Where there is a log, the states are in it too.
            let log = read_log(Path::new(mcap)).unwrap();
            for estimator in &estimators {
                let logged = log
                    .topics
                    .get(&format!("/fused/{estimator}"))
                    .map_or(0, Vec::len);
                assert!(
                    logged > 10,
                    "{}: {estimator}: {logged} logged",
                    name.display()
                );
            }
        }
        eprintln!("{}: {estimators:?} all publish", name.display());
    }
}

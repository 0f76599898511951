//! Two pipelines on one machine joined by the Zenoh bridge, as a robot and a ground station
//! would be: each its own prefix, Zenoh over loopback TCP on a free port. The station imports
//! the robot's fused states and health reports; its logger, health monitor and `echo` see
//! them as their own. An independent Zenoh client (the eclipse-zenoh Python package) reads
//! the robot's keys; garbage put on a key is refused and counted.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use shm_types::HealthState;
use shmfusion_tests::running::Pipeline;
use shmfusion_tests::{leftovers, python, run, unique_prefix, write_config, Log, Started};

/// A TCP port nobody listens on right now (the kernel's choice, released at once).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The default pipeline plus a bridge that listens on `endpoint` and exports the fused states
/// and the health reports.
fn robot_config(dir: &Path, endpoint: &str, encoding: &str) -> PathBuf {
    let text = format!(
        "{}\n[[process]]\nname = \"bridge\"\nkind = \"bridge\"\n[process.bridge]\n\
         listen = [\"{endpoint}\"]\nexport = [\"fused/**\", \"health/*\"]\nencoding = \"{encoding}\"\n",
        shmfusion_config::DEFAULT_TOML
    );
    write_config(dir, "robot.toml", &text)
}

/// A station: a logger, a health monitor (`monitor`: the robot's `health/health` is imported)
/// and a bridge importing the robot's fused states and health reports.
fn station_config(dir: &Path, endpoint: &str, robot_prefix: &str, robot: &Path) -> PathBuf {
    let text = format!(
        "prefix = \"station\"\nlog_dir = \"logs\"\n\n\
         [[process]]\nname = \"logger\"\nkind = \"logger\"\n\n\
         [[process]]\nname = \"monitor\"\nkind = \"health\"\nrate_hz = 2\n\n\
         [[process]]\nname = \"bridge\"\nkind = \"bridge\"\n[process.bridge]\n\
         connect = [\"{endpoint}\"]\n\
         import = [\"{robot_prefix}/fused/**\", \"{robot_prefix}/health/*\"]\n\
         remote_config = \"{}\"\n",
        robot.display()
    );
    write_config(dir, "station.toml", &text)
}

/// The robot's estimators (the default configuration's): each is one exported state channel.
fn fused() -> Vec<String> {
    let config = shmfusion_config::Config::load(None).unwrap();
    config
        .estimators()
        .map(|(_, _, e)| e.name.clone())
        .collect()
}

/// The robot and the station, started in that order.
fn two_domains(tag: &str, encoding: &str) -> (Pipeline, Pipeline, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let robot_toml = robot_config(dir.path(), &endpoint, encoding);
    let robot = Pipeline::start_config(&format!("{tag}r"), Some(&robot_toml));
    let station_toml = station_config(dir.path(), &endpoint, &robot.prefix, &robot_toml);
    let station = Pipeline::start_watched(&format!("{tag}s"), Some(&station_toml), "monitor");
    (robot, station, dir)
}

fn endpoint_of(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    let start = text.find("listen = [\"").unwrap() + "listen = [\"".len();
    text[start..].split('"').next().unwrap().to_string()
}

fn seqs(log: &Log, topic: &str) -> Vec<u64> {
    log.topics
        .get(topic)
        .unwrap_or_else(|| panic!("{topic} not logged: {:?}", log.topics.keys()))
        .iter()
        .map(|m| m.json["header"]["seq"].as_u64().unwrap())
        .collect()
}

#[test]
fn the_station_sees_every_robot_state_and_a_foreign_client_reads_the_keys() {
    let (robot, station, dir) = two_domains("brf", "json");
    let fusion_id = shmfusion_runtime::bus::source_id("fusion");

    // `echo` on the station: the robot's states, with the robot's sequence and source.
    let out = run(
        "shmfusion",
        &[
            "echo",
            "fused/complementary",
            "--prefix",
            &station.prefix,
            "--count",
            "100",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let states: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(states.len(), 100);
    let seq: Vec<u64> = states
        .iter()
        .map(|s| s["header"]["seq"].as_u64().unwrap())
        .collect();
    assert!(seq.windows(2).all(|w| w[1] == w[0] + 1), "{seq:?}");
    assert!(states.iter().all(|s| s["header"]["source_id"] == fusion_id));

    // An independent Zenoh client on the robot's keys.
    if python::has_module("zenoh") {
        let script = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/zenoh_client.py"
        ));
        let key = format!("shmfusion/{}/**", robot.prefix);
        let endpoint = endpoint_of(dir.path());
        let seen: serde_json::Value = serde_json::from_slice(&python::run_script(
            script,
            &["listen", &endpoint, &key, "2.5"],
        ))
        .unwrap();
        for estimator in fused() {
            let entry = &seen[format!("shmfusion/{}/fused/{estimator}", robot.prefix)];
            assert!(
                entry["count"].as_u64().unwrap() >= 100,
                "{estimator}: {seen}"
            );
            assert_eq!(entry["gaps"], 0, "{estimator}: {seen}");
            assert_eq!(
                entry["encodings"],
                serde_json::json!(["application/json;shmfusion/v3/FusedState"]),
                "{seen}"
            );
        }
        let health = &seen[format!("shmfusion/{}/health/health", robot.prefix)];
        assert!(health["count"].as_u64().unwrap() >= 1, "{seen}");
    }

    let station_done = station.finish(Duration::from_millis(500));
    robot.finish(Duration::ZERO);
    let log = station_done.log();
    // Every state of every estimator since the station's bridge started, none missing.
    for estimator in fused() {
        let topic = format!("/fused/{estimator}");
        let s = seqs(&log, &topic);
        assert!(s.len() > 200, "{topic}: {} states", s.len());
        let gaps: u64 = s.windows(2).map(|w| w[1].saturating_sub(w[0] + 1)).sum();
        assert_eq!(gaps, 0, "{topic}: {gaps} states missing");
    }
    assert!(!seqs(&log, "/health/health").is_empty());
    // The station's own monitor judged the imported channels OK at the end.
    let last = log.topics["/health/monitor"].last().unwrap();
    for entry in last.json["entries"].as_array().unwrap() {
        if entry["publisher"].as_str().unwrap().starts_with("/fused/") {
            assert_eq!(entry["state"], HealthState::Ok.name(), "{entry}");
            assert_eq!(entry["sequence_gaps"], 0, "{entry}");
        }
    }
    let counts = bridge_counts(&station_done.mcap, "bridge");
    assert_eq!(
        counts["refused"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum::<u64>(),
        0,
        "{counts}"
    );
    assert_eq!(counts["import_dropped"], 0, "{counts}");
}

/// The last counts line the bridge process printed (`{stem}.{name}.out` beside the log).
fn bridge_counts(mcap: &Path, name: &str) -> serde_json::Value {
    let stem = mcap.file_stem().unwrap().to_string_lossy().to_string();
    let out = mcap.with_file_name(format!("{stem}.{name}.out"));
    let text = std::fs::read_to_string(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .expect("a counts line");
    serde_json::from_str(line).unwrap()
}

/// The station monitor's verdicts on `publisher`: (report publish time, state), in order.
fn verdicts(log: &Log, publisher: &str) -> Vec<(u64, u32)> {
    shmfusion_tests::running::health_by(log, "/health/monitor", publisher)
        .into_iter()
        .map(|h| (h.published_ns, h.state))
        .collect()
}

/// Waits until the station's monitor reports `publisher` in one of `states` (by reading its
/// health reports live).
fn wait_for(station: &Pipeline, publisher: &str, states: &[HealthState], timeout: Duration) -> u64 {
    use shm_types::HealthReport;
    use shmfusion_runtime::{Bus, Subscriber};
    let bus = Bus::open(&station.prefix, "test-probe").unwrap();
    let reports = Subscriber::<HealthReport>::create(&bus, &station.health).unwrap();
    let deadline = Instant::now() + timeout;
    let found = loop {
        let mut found = None;
        reports
            .drain(|r| {
                let hit = r.entries[..r.count as usize].iter().any(|e| {
                    e.name.as_str() == publisher && states.iter().any(|s| *s as u32 == e.state)
                });
                if hit && found.is_none() {
                    found = Some(r.header.publish_ns);
                }
            })
            .unwrap();
        if let Some(at) = found {
            break at;
        }
        assert!(
            Instant::now() < deadline,
            "{publisher} never reached {states:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    drop(reports);
    bus.close();
    found
}

#[test]
fn a_killed_bridge_on_either_side_makes_the_channels_stale_until_it_is_back() {
    let (robot, station, _dir) = two_domains("brk", "bincode");
    let publisher = "/fused/complementary";
    // The health rule: 3 periods of 200 Hz, at least 50 ms, judged every 10 ms.
    let stale_after_ns = 50_000_000u64;

    // The robot's bridge: the link drops, the station's bridge lives on, the channel falls
    // silent: STALE. `up` restarts the bridge, the station reconnects: OK.
    let kill = robot.chaos(&["kill", "bridge"]);
    let killed_ns = kill["at_ns"].as_u64().unwrap();
    let stale_ns = wait_for(
        &station,
        publisher,
        &[HealthState::Stale],
        Duration::from_secs(5),
    );
    let ok_ns = wait_for(
        &station,
        publisher,
        &[HealthState::Ok],
        Duration::from_secs(20),
    );
    assert!(ok_ns > stale_ns);

    // The station's bridge: the republishing node is gone (DEAD: iceoryx2 lists it dead or
    // gone, before the silence would make it STALE); `up` restarts it: OK.
    std::thread::sleep(Duration::from_millis(500));
    let kill2 = station.chaos(&["kill", "bridge"]);
    let killed2_ns = kill2["at_ns"].as_u64().unwrap();
    let down2_ns = wait_for(
        &station,
        publisher,
        &[HealthState::Stale, HealthState::Dead],
        Duration::from_secs(5),
    );
    let ok2_ns = wait_for(
        &station,
        publisher,
        &[HealthState::Ok],
        Duration::from_secs(20),
    );
    assert!(ok2_ns > down2_ns);

    std::thread::sleep(Duration::from_millis(300));
    let station_done = station.finish(Duration::ZERO);
    let robot_done = robot.finish(Duration::ZERO);
    robot_done.assert_only_restarted("bridge");
    station_done.assert_only_restarted("bridge");
    let log = station_done.log();
    let v = verdicts(&log, publisher);
    // The first verdict other than OK after each kill came within the health rule: the stale
    // deadline after the last state that reached the station, plus detection and scheduling
    // slack on a shared machine.
    for (killed, what) in [(killed_ns, "robot"), (killed2_ns, "station")] {
        let (at, state) = *v
            .iter()
            .find(|(at, s)| *at > killed && *s != HealthState::Ok as u32)
            .unwrap_or_else(|| panic!("no verdict after the {what} kill: {v:?}"));
        let late_ms = at.saturating_sub(killed) as f64 * 1e-6;
        eprintln!("{what} bridge killed: state {state} after {late_ms:.1} ms");
        assert!(
            at - killed < stale_after_ns + 500_000_000,
            "{what}: {late_ms} ms"
        );
        if what == "robot" {
            assert_eq!(state, HealthState::Stale as u32, "{v:?}");
        }
    }
    // Back after the second outage, in the log as the live reports said. (Not "OK to the
    // end": four of these tests run two pipelines each on two cores, and a bridged channel may
    // then miss its 50 ms now and again, or fall silent as the pipeline stops.)
    assert!(
        v.iter()
            .any(|&(at, s)| at > down2_ns && s == HealthState::Ok as u32),
        "never OK in the log after the second outage: {v:?}"
    );
}

#[test]
fn garbage_on_a_key_is_refused_counted_and_never_republished() {
    if !python::has_module("zenoh") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let robot_prefix = unique_prefix("brgr");
    let station = unique_prefix("brgs");
    let station_toml = write_config(
        dir.path(),
        "station.toml",
        "prefix = \"station\"\nlog_dir = \"logs\"\n[[process]]\nname = \"logger\"\nkind = \"logger\"\n",
    );
    let import = format!("{robot_prefix}/fused/**");
    let bridge = Started::spawn(
        "shmfusion",
        &[
            "bridge",
            "--prefix",
            &station,
            "--config",
            station_toml.to_str().unwrap(),
            "--listen",
            &endpoint,
            "--import",
            &import,
            "--duration",
            "30",
        ],
    );
    // A reader of the channel the garbage is aimed at, from before it comes.
    let echo = Started::spawn(
        "shmfusion",
        &[
            "echo",
            "fused/complementary",
            "--prefix",
            &station,
            "--json",
            "--duration",
            "6",
        ],
    );
    let script = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/zenoh_client.py"
    ));
    let sent: Vec<String> = serde_json::from_slice(&python::run_script(
        script,
        &["garbage", &endpoint, &robot_prefix],
    ))
    .unwrap();
    let echoed = echo.wait();
    let out = bridge.stop();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let counts: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let expected = |why: &str| sent.iter().filter(|s| *s == why).count() as u64;
    for why in ["decode", "encoding", "layout", "type", "key"] {
        assert_eq!(counts["refused"][why], expected(why), "{why}: {counts}");
    }
    // Only the one valid sample came through, as it was sent (its own sequence and source).
    assert_eq!(counts["imported"], 1, "{counts}");
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&echoed.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0]["header"]["seq"], 7);
    assert_eq!(lines[0]["header"]["source_id"], 99);
    // Refusals are logged (the first of each kind), naming the key.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("refused") && stderr.contains("v999"),
        "{stderr}"
    );
    assert!(leftovers(&station).is_empty(), "{:?}", leftovers(&station));
}

#[test]
fn bad_bridge_settings_are_refused_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = |args: &[&str], needle: &str| {
        let mut all = vec!["bridge", "--prefix", "unused", "--duration", "1"];
        all.extend_from_slice(args);
        let out = run("shmfusion", &all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    bad(&[], "nothing to bridge");
    bad(&["--export", "nosuch/*"], "no channel");
    bad(
        &["--export", "fused/*", "--listen", "udp/127.0.0.1:1"],
        "udp/127.0.0.1:1",
    );
    // The default pipeline publishes its own fused states: importing them too is refused.
    bad(&["--import", "robot/fused/**"], "publishes itself");
    let config = write_config(
        dir.path(),
        "bad.toml",
        "prefix = \"p\"\nlog_dir = \"l\"\n[[process]]\nname = \"bridge\"\nkind = \"bridge\"\n\
         [process.bridge]\nimport = [\"robot/fused/nosuch\"]\n",
    );
    let out = run("shmfusion", &["up", "--config", config.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml:7") && err.contains("matches none"),
        "{err}"
    );
}

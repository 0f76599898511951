//! `shmfusion chaos kill fusion`: `up` restarts the fusion daemon alone; meanwhile the
//! controller (a client) sees its state go stale and commands a stop, and it acts on fused states
//! again as soon as the restarted daemon publishes.

use shm_types::HealthState;
use shmfusion_tests::running::{first_in_state, Pipeline};

const MS: u64 = 1_000_000;

#[test]
fn clients_see_a_dead_fusion_daemon_as_stale_and_recover() {
    let pipeline = Pipeline::start("restart");
    std::thread::sleep(std::time::Duration::from_millis(500));
    let kill = pipeline.chaos(&["kill", "fusion"]);
    let killed_ns = kill["at_ns"].as_u64().unwrap();
    let done = pipeline.finish(std::time::Duration::from_secs_f64(3.0));
    assert!(done.output.status.success(), "{}", done.stderr);
    for (name, restarts) in done.restarts() {
        assert_eq!(
            restarts,
            u64::from(name == "fusion"),
            "{name}: {}",
            done.summary
        );
    }
    let log = done.log();

    let dead = first_in_state(&log, "/fused/complementary", HealthState::Dead, killed_ns)
        .expect("the monitor never said the fusion daemon was dead");
    eprintln!(
        "kill fusion -> DEAD published: {:.1} ms",
        (dead.published_ns - killed_ns) as f64 / 1e6
    );
    assert!(dead.published_ns - killed_ns <= 50 * MS + 10 * MS);

    // The controller: valid commands before, a stop (state stale) after, valid again later.
    let commands = &log.topics["/command/controller"];
    let valid = |m: &&shmfusion_tests::Logged| m.json["state_valid"] == true;
    assert!(commands
        .iter()
        .filter(|m| m.log_time < killed_ns)
        .any(|m| valid(&m)));
    let stale = commands
        .iter()
        .find(|m| m.log_time > killed_ns && !valid(m))
        .expect("the controller never noticed");
    let back = commands
        .iter()
        .find(|m| m.log_time > stale.log_time && valid(m))
        .expect("the controller never acted on a state again");
    let first_new_state = log.topics["/fused/complementary"]
        .iter()
        .find(|m| m.log_time > killed_ns)
        .expect("the restarted daemon never published")
        .log_time;
    eprintln!(
        "kill fusion -> controller stops: {:.1} ms; -> restarted daemon's first state: {:.0} ms; -> controller acts again: {:.0} ms",
        (stale.log_time - killed_ns) as f64 / 1e6,
        (first_new_state - killed_ns) as f64 / 1e6,
        (back.log_time - killed_ns) as f64 / 1e6
    );
    // The controller's stale limit (50 ms) plus its period (10 ms), with slack for load.
    assert!(stale.log_time - killed_ns <= 50 * MS + 10 * MS + 100 * MS);
    // While it was stale it commanded a stop, and it acted again within two of its periods
    // (plus slack) of the first new state.
    assert!(commands
        .iter()
        .filter(|m| m.log_time >= stale.log_time && m.log_time < back.log_time)
        .all(|m| m.json["forward_speed_cmd_m_s"] == 0.0));
    assert!(back.log_time - first_new_state <= 20 * MS + 100 * MS);
    first_in_state(
        &log,
        "/fused/complementary",
        HealthState::Ok,
        first_new_state,
    )
    .expect("the monitor never said OK again");
}

//! The logger killed with SIGKILL: its file reads (with the mcap crate and with the `mcap`
//! Python package) up to its last completed chunk, which is at most a second old; the restarted
//! logger writes a new file beside it instead of overwriting it.

use shmfusion_tests::running::{log_files, salvage, Pipeline};

const MS: u64 = 1_000_000;

#[test]
fn a_killed_logger_loses_at_most_a_second_and_nothing_before() {
    let pipeline = Pipeline::start("logkill");
    std::thread::sleep(std::time::Duration::from_millis(1_700));
    let kill = pipeline.chaos(&["kill", "logger"]);
    let killed_ns = kill["at_ns"].as_u64().unwrap();
    let done = pipeline.finish(std::time::Duration::from_secs_f64(2.5));
    assert!(done.output.status.success(), "{}", done.stderr);
    done.assert_only_restarted("logger");
    let files = log_files(&done);
    assert_eq!(
        files.len(),
        2,
        "expected the killed logger's file and its successor's"
    );

    let (count, newest) = salvage(&files[0]);
    assert!(count > 0);
    let lost_ns = killed_ns - newest;
    eprintln!(
        "kill -9 logger: newest salvaged message {:.0} ms before the kill",
        lost_ns as f64 / 1e6
    );
    // At most the flush period (1 s), with 100 ms for the logger reading late on a loaded
    // machine.
    assert!(
        lost_ns <= 1_000 * MS + 100 * MS,
        "lost {:.0} ms",
        lost_ns as f64 / 1e6
    );
    // The successor's file is whole and continues after the kill.
    let next = shmfusion_tests::read_log(&files[1]).unwrap();
    let first = next
        .topics
        .values()
        .flat_map(|m| m.iter().map(|m| m.log_time))
        .min()
        .unwrap();
    assert!(
        first > killed_ns - 1_000 * MS,
        "the new file starts too early"
    );
}

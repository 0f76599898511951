//! The logger past a full disk (here: a file size limit set on the running logger with
//! prlimit, which works without privileges and without a dedicated file system): it stops with a
//! clear error naming the file, its file reads up to its last whole chunk, `up` restarts it into
//! a new file, and every other process carries on.

use shmfusion_tests::running::{log_files, salvage, Pipeline};

#[test]
fn a_full_disk_stops_the_logger_with_a_clear_error_and_the_rest_carries_on() {
    let pipeline = Pipeline::start("logfull");
    let logger = pipeline.pid_of("logger");
    let mcap = pipeline.mcap();
    // Let the logger close a chunk or two first, so the file holds messages before it is full.
    std::thread::sleep(std::time::Duration::from_millis(1_500));
    let written = std::fs::metadata(&mcap).unwrap().len();
    // Room for a few more chunks' worth, then the "disk" is full.
    let limit = libc::rlimit {
        rlim_cur: written + 48 * 1024,
        rlim_max: libc::RLIM_INFINITY,
    };
    // SAFETY: prlimit on a process this test's `up` started, with a valid rlimit.
    let rc = unsafe {
        libc::prlimit(
            logger as libc::pid_t,
            libc::RLIMIT_FSIZE,
            &limit,
            std::ptr::null_mut(),
        )
    };
    assert_eq!(rc, 0, "prlimit: {}", std::io::Error::last_os_error());
    let done = pipeline.finish(std::time::Duration::from_secs_f64(3.0));

    // The logger said what happened, naming the file.
    let error = done
        .stderr
        .lines()
        .find(|l| l.contains("the disk or the file size limit is full"))
        .unwrap_or_else(|| panic!("no clear error:\n{}", done.stderr));
    eprintln!("{error}");
    assert!(error.contains(&*mcap.to_string_lossy()), "{error}");
    // Every other process carried on, unrestarted, and stopped cleanly.
    for p in done.summary["processes"].as_array().unwrap() {
        if p["name"] != "logger" {
            assert_eq!(p["restarts"], 0, "{p}");
            assert_eq!(p["exit"], "exit 0", "{p}");
        }
    }
    let fusion = &done.process("fusion")["report"];
    let ticks = fusion["ticks_run"].as_f64().unwrap();
    let expected = fusion["rate_hz"].as_f64().unwrap() * fusion["wall_s"].as_f64().unwrap();
    // (Loose: the machine, not the logger, decides how many ticks a loaded debug build misses.)
    assert!(
        ticks >= 0.8 * expected,
        "fusion ran {ticks} of {expected:.0} ticks"
    );
    // The full file reads up to its last whole chunk.
    let (count, _) = salvage(&mcap);
    assert!(count > 0);
    assert!(
        log_files(&done).len() >= 2,
        "the restarted logger wrote no new file"
    );
}

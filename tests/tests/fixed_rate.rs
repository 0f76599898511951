//! The fusion loop runs on absolute deadlines, and keeps them on a busy machine: with every core
//! kept busy by this test, 3 s at 200 Hz accounts for every deadline up to the last one (run, or
//! skipped because a newer one was already due, never run late behind it), skips few, and ends
//! on time against the wall clock. As root the daemon runs under SCHED_FIFO (as `bench
//! --realtime` runs it), so that the other work of a shared machine cannot delay its wake-ups and
//! the bound on skipped ticks judges the loop alone; otherwise the bound is a loose one.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use shmfusion_tests::{leftovers, run, unique_prefix};

const DURATION_S: f64 = 3.0;
const RATE_HZ: f64 = 200.0;

#[test]
fn a_loaded_machine_costs_the_loop_a_few_skipped_ticks_and_no_drift() {
    // A busy thread per core: every core is taken whenever the daemon wants one.
    let stop = Arc::new(AtomicBool::new(false));
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let hogs: Vec<_> = (0..cores)
        .map(|_| {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let prefix = unique_prefix("rate");
    // SAFETY: geteuid cannot fail.
    let realtime = unsafe { libc::geteuid() } == 0;
    let daemon = shmfusion_tests::program("shmfusion-fusion");
    let duration = DURATION_S.to_string();
    let daemon_args = [
        "--name",
        "fusion",
        "--prefix",
        &prefix,
        "--duration",
        &duration,
    ];
    let started = Instant::now();
    let out = if realtime {
        let mut args = vec!["-f", "10", daemon.to_str().unwrap()];
        args.extend_from_slice(&daemon_args);
        std::process::Command::new("chrt")
            .args(&args)
            .output()
            .unwrap()
    } else {
        run("shmfusion-fusion", &daemon_args)
    };
    let wall = started.elapsed();
    stop.store(true, Ordering::Relaxed);
    for hog in hogs {
        hog.join().unwrap();
    }
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let skipped = report["ticks_skipped"].as_u64().unwrap();
    let run_ticks = report["ticks_run"].as_u64().unwrap();
    let last_deadline_s = report["last_deadline_s"].as_f64().unwrap();
    eprintln!("{run_ticks} run, {skipped} skipped in {wall:?}: {report}");
    // Tick k is due at k/200 s: every deadline up to the last one the loop reached is accounted
    // for, run or skipped.
    let due = (last_deadline_s * RATE_HZ).round() as u64 + 1;
    assert_eq!(run_ticks + skipped, due, "{report}");
    // The load costs a few ticks at most: a tick is microseconds of work, and a real-time
    // process that wakes gets a core at once (without real time, its share of a shared machine).
    let most = if realtime { due / 50 } else { due / 4 };
    assert!(
        skipped <= most,
        "{skipped} of {due} ticks skipped under load"
    );
    // The loop ran to the end of its duration, and its deadlines kept to the wall clock: the
    // last one is within a period of the end, and the process took about as long as it ran
    // (its start-up, a few hundred milliseconds in a debug build, comes on top).
    assert!(
        (DURATION_S - 2.0 / RATE_HZ..=DURATION_S + 1e-9).contains(&last_deadline_s),
        "last deadline at {last_deadline_s} s: {report}"
    );
    assert!(
        wall >= Duration::from_secs_f64(DURATION_S)
            && wall < Duration::from_secs_f64(DURATION_S + 10.0),
        "ran for {wall:?}"
    );
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

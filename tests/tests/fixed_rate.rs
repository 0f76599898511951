//! The fusion loop runs on absolute deadlines: in 60 s at 200 Hz it runs a tick for every
//! deadline it reaches, about 12 000. Ticks it had to skip because the machine stalled it for more
//! than 100 ms (possible on a loaded CI machine) count as scheduled, not as drift; they are
//! reported.

use shmfusion_tests::{leftovers, run, unique_prefix};

#[test]
fn sixty_seconds_at_200_hz_is_12000_ticks() {
    let prefix = unique_prefix("rate");
    let out = run(
        "shmfusion-fusion",
        &["--name", "fusion", "--prefix", &prefix, "--duration", "60"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let skipped = report["ticks_skipped"].as_u64().unwrap();
    let ticks = report["ticks_run"].as_u64().unwrap() + skipped;
    let last_deadline_s = report["last_deadline_s"].as_f64().unwrap();
    if skipped > 0 {
        eprintln!("note: {skipped} ticks skipped after a stall: {report}");
    }
    // Tick k is due at k/200 s: every deadline up to the last one the loop reached ran (or was
    // skipped after a stall, counted). Judged against the schedule's own last deadline, not the
    // wall time at exit: a loaded machine may hold the process up between its last tick and its
    // exit, which is no drift.
    let due = (last_deadline_s * 200.0).round() as u64 + 1;
    assert_eq!(
        ticks, due,
        "{ticks} ticks up to {last_deadline_s} s: {report}"
    );
    // The loop ran to the end of its 60 s.
    assert!(
        (59.9..=60.0 + 1e-9).contains(&last_deadline_s),
        "last deadline at {last_deadline_s} s: {report}"
    );
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

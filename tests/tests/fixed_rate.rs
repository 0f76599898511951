//! The fusion loop runs on absolute deadlines: after 60 s at 200 Hz its schedule has reached
//! tick 12 000 ±1 of the wall time. Ticks it had to skip because the machine stalled it for more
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
    let wall_s = report["wall_s"].as_f64().unwrap();
    if skipped > 0 {
        eprintln!("note: {skipped} ticks skipped after a stall: {report}");
    }
    // Tick k is due at k/200 s; every due tick within the wall time ran.
    let due = (wall_s * 200.0).floor() + 1.0;
    assert!(
        (ticks as f64 - due).abs() <= 1.0,
        "{ticks} ticks in {wall_s} s: {report}"
    );
    assert!((ticks as i64 - 12_000).abs() <= 1, "{report}");
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

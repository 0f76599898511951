//! The independent Python references (the `mcap` reader, imufusion): CI must have them
//! (`.ci/run` installs them); elsewhere a check that needs a missing one is skipped, loudly.

use std::ffi::OsStr;
use std::path::Path;

/// Whether Python can import `module`; outside CI a missing one prints why the check is
/// skipped, in CI it fails the test.
pub fn has_module(module: &str) -> bool {
    let present = std::process::Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !present {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have the {module} Python package"
        );
        eprintln!("SKIPPED a cross-check: `pip install {module}` to run it");
    }
    present
}

/// Runs `script` with `args` and returns its standard output; a failing script fails the test.
pub fn run_script<S: AsRef<OsStr>>(script: &Path, args: &[S]) -> Vec<u8> {
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 {}: {e}", script.display()));
    assert!(
        out.status.success(),
        "{}: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

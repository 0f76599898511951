//! Shared memory and services of a pipeline are its user's alone: every file iceoryx2 creates
//! for it has no group or other permission bits, and a second Unix user can neither open those
//! files, nor read samples, nor publish. The second user is created by the test (which needs
//! root for that) and removed afterwards; without root the test says so and skips.

use std::process::Command;

use shmfusion_tests::{leftovers, program, unique_prefix, Started};

/// A system user that exists while this lives.
struct TemporaryUser(String);

impl TemporaryUser {
    fn create(name: &str) -> Option<Self> {
        let ok = Command::new("useradd")
            .args([
                "--system",
                "--no-create-home",
                "--shell",
                "/usr/sbin/nologin",
                name,
            ])
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Self(name.to_string()))
    }
}

impl Drop for TemporaryUser {
    fn drop(&mut self) {
        let _ = Command::new("userdel").arg(&self.0).status();
    }
}

#[test]
fn another_user_can_neither_read_nor_publish() {
    // SAFETY: getuid cannot fail.
    if unsafe { libc::getuid() } != 0 {
        eprintln!("SKIPPED the second-user security test: it must run as root to create a user");
        return;
    }
    let prefix = unique_prefix("sec");
    let driver = Started::spawn(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "20"],
    );
    // Wait for the driver's service files.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while leftovers(&prefix).len() < 3 {
        assert!(
            std::time::Instant::now() < deadline,
            "the driver never created its service"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));

    // Owner-only permissions on every file of the pipeline. (Checked after the driver is
    // stopped, so that a failure leaves no shared memory behind.)
    use std::os::unix::fs::PermissionsExt;
    let files = leftovers(&prefix);
    let open_to_others: Vec<_> = files
        .iter()
        .filter_map(|f| {
            let mode = std::fs::metadata(f).ok()?.permissions().mode() & 0o777;
            (mode & 0o077 != 0).then(|| format!("{}: mode {mode:o}", f.display()))
        })
        .collect();

    let name = format!("sfx{}", std::process::id() % 1_000_000);
    let intruder = TemporaryUser::create(&name).map(|user| {
        let out = Command::new("setpriv")
            .args([
                "--reuid",
                &user.0,
                "--regid",
                &user.0,
                "--clear-groups",
                "--",
            ])
            .arg(program("shmfusion-test-intruder"))
            .arg(&prefix)
            // SAFETY: getuid cannot fail.
            .arg(unsafe { libc::getuid() }.to_string())
            .arg(shmfusion_runtime::bus::iceoryx_root())
            .args(&files)
            .output()
            .unwrap();
        drop(user);
        out
    });
    let out = driver.stop();
    assert!(out.status.success());
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
    assert!(open_to_others.is_empty(), "{open_to_others:?}");

    let Some(out) = intruder else {
        eprintln!("SKIPPED the second-user part of the security test: useradd {name} failed");
        return;
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    eprintln!("intruder: {report}");
    assert_ne!(report["uid"], 0, "the intruder ran as root");
    assert_eq!(report["files_tried"].as_u64(), Some(files.len() as u64));
    assert!(files.len() >= 3, "{files:?}");
    assert_eq!(report["files_opened"], serde_json::json!([]), "{report}");
    assert_eq!(report["received"], 0, "{report}");
    assert_ne!(report["subscribe"], "ok", "{report}");
    assert_ne!(report["publish"], "ok", "{report}");
}

/// Runs `program args` as `user` (root only), returning its output.
fn run_as(user: &str, program_name: &str, args: &[&str]) -> std::process::Output {
    Command::new("setpriv")
        .args(["--reuid", user, "--regid", user, "--clear-groups", "--"])
        .arg(program(program_name))
        .args(args)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap()
}

#[test]
fn users_are_apart_a_pipeline_of_one_does_not_block_another() {
    // SAFETY: getuid cannot fail.
    if unsafe { libc::getuid() } != 0 {
        eprintln!("SKIPPED the users-apart test: it must run as root to create a user");
        return;
    }
    // Root runs a pipeline's driver first (its iceoryx2 files are root's own)...
    let prefix = unique_prefix("apart");
    let root = Started::spawn(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "1"],
    )
    .wait();
    assert!(root.status.success());
    // ...then another user runs one of the same prefix, at the same time as root's next one.
    let name = format!("sfa{}", std::process::id() % 1_000_000);
    let Some(user) = TemporaryUser::create(&name) else {
        eprintln!("SKIPPED the users-apart test: useradd {name} failed");
        return;
    };
    let root_again = Started::spawn(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "1.5"],
    );
    let theirs = run_as(
        &user.0,
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "0.5"],
    );
    let ours = root_again.wait();
    assert!(
        theirs.status.success(),
        "the other user's driver failed: {}",
        String::from_utf8_lossy(&theirs.stderr)
    );
    assert!(
        ours.status.success(),
        "{}",
        String::from_utf8_lossy(&ours.stderr)
    );
    // Each left nothing behind in its own domain.
    let uid: u32 = String::from_utf8(
        Command::new("id")
            .args(["-u", &user.0])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap()
    .trim()
    .parse()
    .unwrap();
    let theirs_left: Vec<_> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&shmfusion_runtime::bus::file_prefix_of(&prefix, uid))
        })
        .map(|e| e.path())
        .collect();
    drop(user);
    assert!(theirs_left.is_empty(), "{theirs_left:?}");
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn a_shared_memory_file_of_the_domain_owned_by_another_user_is_refused_at_once() {
    // SAFETY: getuid cannot fail.
    if unsafe { libc::getuid() } != 0 {
        eprintln!("SKIPPED: chown needs root");
        return;
    }
    let prefix = unique_prefix("squat");
    // Another user got there first with the domain's node counter.
    let squatted = std::path::PathBuf::from("/dev/shm").join(format!(
        "{}iox2_.global_mgmt",
        shmfusion_runtime::bus::file_prefix(&prefix)
    ));
    std::fs::write(&squatted, b"").unwrap();
    let nobody = 65534;
    std::os::unix::fs::chown(&squatted, Some(nobody), Some(nobody)).unwrap();
    let started = std::time::Instant::now();
    let out = Started::spawn(
        "shmfusion-imu",
        &["--name", "imu", "--prefix", &prefix, "--duration", "5"],
    )
    .wait();
    let took = started.elapsed();
    let _ = std::fs::remove_file(&squatted);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains(&squatted.display().to_string())
            && stderr.contains(&format!("belongs to user {nobody}")),
        "{stderr}"
    );
    assert!(took < std::time::Duration::from_secs(3), "took {took:?}");
}

//! Serial sources through pseudo-terminals: every kind of bad line is counted and skipped, good
//! lines are published stamped at receipt, and a device that goes away is reopened.

use std::path::Path;
use std::time::Duration;

use shm_types::{Channel, GnssFix, ImuSample, SensorKind};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::{Bus, Subscriber};
use shmfusion_tests::sources::{
    collect, log_records, point_link, spawn_json_logging, wait_for_service, Pty,
};
use shmfusion_tests::{leftovers, unique_prefix, write_config};

const WAIT: Duration = Duration::from_secs(10);

fn serial_config(dir: &Path, prefix: &str, kind: &str, link: &Path, format: &str) -> String {
    let text = format!(
        "prefix = \"{prefix}\"\nlog_dir = \"{}\"\n\n[[process]]\nname = \"dev\"\nkind = \"{kind}\"\n\
         rate_hz = 50.0\nsource = \"serial\"\n\n[process.serial]\npath = \"{}\"\nbaud = 115200\nformat = \"{format}\"\n",
        dir.display(),
        link.display()
    );
    write_config(dir, "serial.toml", &text)
        .to_string_lossy()
        .into_owned()
}

/// A serial driver of `kind` (publishing `channel` as process `dev`) on a pseudo-terminal
/// behind a link in a fresh directory, reading lines of `format`; returns once the driver has
/// configured the tty.
struct Attached<T: shm_types::Payload> {
    prefix: String,
    dir: tempfile::TempDir,
    link: std::path::PathBuf,
    pty: Pty,
    driver: shmfusion_tests::Started,
    bus: Bus,
    sub: Subscriber<T>,
}

fn attach<T: shm_types::Payload>(
    tag: &str,
    kind: &str,
    channel: Channel,
    format: &str,
) -> Attached<T> {
    let prefix = unique_prefix(tag);
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("tty");
    let pty = Pty::open();
    point_link(&link, &pty.slave_path);
    let config = serial_config(dir.path(), &prefix, kind, &link, format);
    let driver = spawn_json_logging(
        &format!("shmfusion-{kind}"),
        &["--config", &config, "--name", "dev"],
    );
    assert!(wait_for_service(&prefix, channel, "dev", WAIT));
    let bus = Bus::open(&prefix, "counter").unwrap();
    let sub = Subscriber::<T>::create(&bus, "dev").unwrap();
    assert!(
        pty.wait_for_raw_mode(WAIT),
        "the driver never configured the tty"
    );
    Attached {
        prefix,
        dir,
        link,
        pty,
        driver,
        bus,
        sub,
    }
}

/// Stops the driver, which must exit cleanly, and returns its output and its final counters.
fn stop_and_count(driver: shmfusion_tests::Started) -> (std::process::Output, serde_json::Value) {
    let out = driver.stop();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let counts = final_counts(&out.stderr);
    (out, counts)
}

/// Stops the driver, checks its final counts of published samples and bad lines by kind, and
/// that nothing is left behind; returns its output and counters for more checks.
fn finish<T: shm_types::Payload>(
    driver: shmfusion_tests::Started,
    (sub, bus, prefix): (Subscriber<T>, Bus, String),
    published: u64,
    bad_by_kind: &str,
) -> (std::process::Output, serde_json::Value) {
    let (out, counts) = stop_and_count(driver);
    assert_eq!(counts["published"], published, "{counts}");
    assert_eq!(counts["bad_by_kind"], bad_by_kind, "{counts}");
    drop(sub);
    bus.close();
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
    (out, counts)
}

/// The `done` record's fields from the driver's JSON log.
fn final_counts(stderr: &[u8]) -> serde_json::Value {
    let done = log_records(stderr, "done");
    assert_eq!(done.len(), 1, "{}", String::from_utf8_lossy(stderr));
    done[0]["fields"].clone()
}

/// A device line with raw codes `i` on every axis, time `i`.
fn device_line(i: i64) -> String {
    format!("{i},{},16384,{},0,0,109,0,-436,{i}\r\n", -i, 2 * i)
}

#[test]
fn device_lines_bad_lines_and_a_device_that_goes_away() {
    let Attached {
        prefix,
        dir: _dir,
        link,
        pty: first,
        driver,
        bus,
        sub,
    } = attach::<ImuSample>("tty", "imu", Channel::Sensor(SensorKind::Imu), "device");

    let before = monotonic_ns();
    let mut stream = Vec::new();
    for i in 0..10 {
        stream.extend(device_line(i).into_bytes());
    }
    stream.extend(b"1,2,3\r\n"); // field count
    stream.extend(b"1,2,3,4,5,6,7,8,9,10,11\r\n"); // field count
    stream.extend(b"1,2,x3,4,5,6,7,8,9,10\r\n"); // not a number
    stream.extend(b"1,2,3.5,4,5,6,7,8,9,10\r\n"); // not an integer code
    stream.extend("9".repeat(400).into_bytes()); // overlong ...
    stream.extend(b"\r\n");
    stream.extend([0xff, 0xfe, 0x00, 0x13, 0x80, b'\r', b'\n']); // binary garbage
    stream.extend(b"\r\n"); // empty: ignored, not bad
    for i in 10..20 {
        stream.extend(device_line(i).into_bytes());
    }
    // Written in small pieces, as a UART delivers it.
    for piece in stream.chunks(7) {
        first.write(piece);
    }
    let samples = collect(&sub, 20, WAIT);
    let after = monotonic_ns();
    assert_eq!(samples.len(), 20);
    for (i, s) in samples.iter().enumerate() {
        let i = i as f64;
        // Board (x, y, z) → FLU (y, −x, z); the codes are the line's.
        assert!((s.specific_force_m_s2[0] - (-i) * 9.80665 / 16384.0).abs() < 1e-12);
        assert!((s.specific_force_m_s2[1] + i * 9.80665 / 16384.0).abs() < 1e-12);
        assert!((s.angular_rate_rad_s[1] + (2.0 * i / 131.0).to_radians()).abs() < 1e-12);
        // Stamped at receipt, in this test's CLOCK_MONOTONIC window, in order.
        assert!(s.header.sample_ns >= before && s.header.sample_ns <= after);
    }
    assert!(samples
        .windows(2)
        .all(|w| w[0].header.sample_ns <= w[1].header.sample_ns));

    // The device goes away mid-line: the pty's other end closes (reads give EIO). A new
    // device appears behind the same path; the driver reopens it and goes on.
    first.write(b"5,5,5");
    let second = Pty::open();
    point_link(&link, &second.slave_path);
    drop(first);
    if !second.wait_for_raw_mode(WAIT) {
        let out = driver.stop();
        panic!(
            "the driver never reopened the device ({:?}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for i in 20..25 {
        second.write(device_line(i).as_bytes());
    }
    let more = collect(&sub, 5, WAIT);
    assert_eq!(more.len(), 5);
    assert!((more[0].specific_force_m_s2[0] + 20.0 * 9.80665 / 16384.0).abs() < 1e-12);

    assert_eq!(sub.gaps(), 0);
    let (out, counts) = finish(
        driver,
        (sub, bus, prefix),
        25,
        "field_count=2 value=2 overlong=1 binary=1",
    );
    assert_eq!(counts["reopens"], 1, "{counts}");
    let gone = log_records(&out.stderr, "device went away");
    assert!(!gone.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    // Bad lines are logged at a limited rate: six arrived within a second, one warning.
    let warned = log_records(&out.stderr, "bad input skipped");
    assert!(
        !warned.is_empty() && warned.len() < 6,
        "{} warnings",
        warned.len()
    );
}

#[test]
fn nmea_sentences_with_bad_checksums_and_garbage() {
    let Attached {
        prefix,
        dir: _dir,
        pty,
        driver,
        bus,
        sub,
        ..
    } = attach::<GnssFix>("nmea", "gnss", Channel::Sensor(SensorKind::Gnss), "nmea");

    // Real receiver output (u-blox order: RMC, VTG, GGA per epoch), with bad lines between.
    let epoch = [
        "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A",
        "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48",
        "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47",
        "$GPGSA,A,3,04,05,,09,12,,,24,,,,,2.5,1.3,2.1*39",
    ];
    let bad = [
        "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48", // checksum
        "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",    // no checksum
        "$GPGGA,123519,4807.038,N*27", // too few fields (checksum right)
        "$GPGGA,123519,48x7.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*0F", // not a number
    ];
    for line in epoch.iter().chain(&bad).chain(&epoch) {
        pty.write(format!("{line}\r\n").as_bytes());
    }
    pty.write(&[0x00, 0xff, b'$', 0x80, b'\r', b'\n']);
    pty.write(format!("${}*00\r\n", "A".repeat(120)).as_bytes());
    let fixes = collect(&sub, 2, WAIT);
    assert_eq!(fixes.len(), 2, "{fixes:?}");
    for fix in &fixes {
        assert!((fix.latitude_rad.to_degrees() - (48.0 + 7.038 / 60.0)).abs() < 1e-9);
        assert!((fix.height_m - (545.4 + 46.9)).abs() < 1e-9);
        assert_eq!((fix.fix_kind, fix.satellites), (2, 8));
        // VTG came after RMC: its 5.5 kn on 54.7° is the velocity of the fix.
        let speed = 5.5 * 1852.0 / 3600.0;
        assert!((fix.velocity_ned_m_s[0] - speed * 54.7f64.to_radians().cos()).abs() < 1e-9);
    }
    finish(
        driver,
        (sub, bus, prefix),
        2,
        "field_count=1 checksum=2 value=1 overlong=1 binary=1",
    );
}

#[test]
fn encoder_lines_become_odometry_with_bad_lines_counted() {
    let Attached {
        prefix,
        dir: _dir,
        pty,
        driver,
        bus,
        sub,
        ..
    } = attach::<shm_types::OdometrySample>(
        "odo",
        "odometry",
        Channel::Sensor(SensorKind::Odometry),
        "encoders",
    );

    // The default geometry: 50 mm wheels, 1024 counts per revolution. Every 20 ms on the
    // board's clock the left wheel advances 16 counts and the right 32.
    let good = |i: i64| format!("$ODO,{},{},{}\r\n", 1000 + 20 * i, 16 * i, 32 * i);
    pty.write(good(0).as_bytes());
    pty.write(b"$ODO,1010,5\r\n"); // field count
    pty.write(b"$ODO,1010,5,x\r\n"); // value
    pty.write(b"$GPGGA,1,2,3\r\n"); // another device's line
    pty.write(good(1).as_bytes());
    pty.write(good(2).as_bytes());
    let samples = collect(&sub, 3, WAIT);
    assert_eq!(samples.len(), 3, "{samples:?}");
    let tick = std::f64::consts::TAU * 0.05 / 1024.0;
    let (left, right) = (16.0 * tick / 0.02, 32.0 * tick / 0.02);
    for s in &samples[1..] {
        assert!((s.left_speed_m_s - left).abs() < 1e-9, "{s:?}");
        assert!((s.right_speed_m_s - right).abs() < 1e-9, "{s:?}");
        assert!(
            (s.yaw_rate_rad_s - (right - left) / 0.30).abs() < 1e-9,
            "{s:?}"
        );
    }
    assert_eq!((samples[2].left_ticks, samples[2].right_ticks), (32, 64));
    finish(
        driver,
        (sub, bus, prefix),
        3,
        "field_count=1 value=1 format=1",
    );
}

//! Replay sources: the x-io recording is published completely and exactly by two driver
//! processes at once, and a shmfusion MCAP log is re-published sample for sample.

use std::time::Duration;

use shm_types::Channel;
use shm_types::{ImuSample, MagSample, SensorKind};
use shmfusion_formats::{Format, SensorSample};
use shmfusion_runtime::{Bus, Subscriber};
use shmfusion_tests::sources::{collect, wait_for_service, xio_file};
use shmfusion_tests::{leftovers, unique_prefix, write_config, Started};

const XIO_ROWS: usize = 13_514;

fn replay_process(name: &str, kind: &str, table: &str) -> String {
    format!(
        "[[process]]\nname = \"{name}\"\nkind = \"{kind}\"\nrate_hz = 100.0\nsource = \"replay\"\n\n\
         [process.replay]\n{table}\n"
    )
}

/// Every recorded sample with its payload as read from the file.
fn recorded<T>(
    path: &std::path::Path,
    format: &Format,
    pick: fn(SensorSample) -> Option<T>,
) -> Vec<T> {
    shmfusion_formats::open(path, format)
        .unwrap()
        .map(|r| r.unwrap())
        .filter_map(pick)
        .collect()
}

#[test]
fn xio_recording_is_published_completely_by_imu_and_magnetometer_drivers() {
    let prefix = unique_prefix("xio");
    let dir = tempfile::tempdir().unwrap();
    let xio = xio_file();
    let table = format!(
        "path = \"{}\"\nformat = \"xio\"\ntiming = \"fast\"\nfast_rate_hz = 5000\nwait_for_subscribers = 1",
        xio.display()
    );
    let text = format!(
        "prefix = \"{prefix}\"\nlog_dir = \"{}\"\n\n{}\n{}",
        dir.path().display(),
        replay_process("imu", "imu", &table),
        replay_process("magnetometer", "magnetometer", &table)
    );
    let config = write_config(dir.path(), "replay.toml", &text);
    let config = config.to_str().unwrap();

    // The drivers first: they create their services lossless, then wait for a subscriber.
    // One motion epoch for both, as `shmfusion up` gives: they share the time base.
    let epoch = shmfusion_runtime::clock::monotonic_ns().to_string();
    let imu = Started::spawn(
        "shmfusion-imu",
        &["--config", config, "--name", "imu", "--epoch-ns", &epoch],
    );
    let mag = Started::spawn(
        "shmfusion-magnetometer",
        &[
            "--config",
            config,
            "--name",
            "magnetometer",
            "--epoch-ns",
            &epoch,
        ],
    );
    let wait = Duration::from_secs(10);
    assert!(wait_for_service(
        &prefix,
        Channel::Sensor(SensorKind::Imu),
        "imu",
        wait
    ));
    assert!(wait_for_service(
        &prefix,
        Channel::Sensor(SensorKind::Magnetometer),
        "magnetometer",
        wait
    ));
    let bus = Bus::open(&prefix, "counter").unwrap();
    let imu_sub = Subscriber::<ImuSample>::create(&bus, "imu").unwrap();
    let mag_sub = Subscriber::<MagSample>::create(&bus, "magnetometer").unwrap();
    // One loop drains both; the lossless services make the drivers wait whenever it lags.
    let (mut imu_samples, mut mag_samples) = (Vec::new(), Vec::new());
    let mut stalled = false;
    let end = std::time::Instant::now() + Duration::from_secs(30);
    while (imu_samples.len() < XIO_ROWS || mag_samples.len() < XIO_ROWS)
        && std::time::Instant::now() < end
    {
        imu_sub.drain(|s| imu_samples.push(*s)).unwrap();
        mag_sub.drain(|s| mag_samples.push(*s)).unwrap();
        // Once, fall far behind: 400 ms is 2000 samples at 5 kHz, four queues full. Without
        // backpressure this loses samples; with it the drivers wait.
        let stall = imu_samples.len() >= 5000 && !stalled;
        stalled |= stall;
        std::thread::sleep(Duration::from_millis(if stall { 400 } else { 2 }));
    }
    // Nothing more comes after the file's end.
    std::thread::sleep(Duration::from_millis(100));
    let extra = imu_sub.drain(|_| {}).unwrap() + mag_sub.drain(|_| {}).unwrap();
    let imu_out = imu.stop();
    let mag_out = mag.stop();
    assert!(
        imu_out.status.success(),
        "{}",
        String::from_utf8_lossy(&imu_out.stderr)
    );
    assert!(
        mag_out.status.success(),
        "{}",
        String::from_utf8_lossy(&mag_out.stderr)
    );

    assert_eq!(imu_samples.len(), XIO_ROWS, "imu samples received");
    assert_eq!(mag_samples.len(), XIO_ROWS, "magnetometer samples received");
    assert_eq!(extra, 0);
    assert!(stalled);
    assert_eq!((imu_sub.gaps(), mag_sub.gaps()), (0, 0));

    // Sample for sample the file's values, with the file's time steps to the nanosecond, and
    // both drivers on the same time base.
    let file_imu = recorded(&xio, &Format::Xio, |r| match r {
        SensorSample::Imu(s) => Some(s),
        _ => None,
    });
    let file_mag = recorded(&xio, &Format::Xio, |r| match r {
        SensorSample::Magnetometer(s) => Some(s),
        _ => None,
    });
    let offset = imu_samples[0].header.sample_ns - file_imu[0].header.sample_ns;
    assert_eq!(
        mag_samples[0].header.sample_ns - file_mag[0].header.sample_ns,
        offset
    );
    for (i, (got, want)) in imu_samples.iter().zip(&file_imu).enumerate() {
        assert_eq!(got.header.seq, i as u64);
        assert_eq!(
            got.header.sample_ns - offset,
            want.header.sample_ns,
            "imu {i}"
        );
        assert_eq!(got.specific_force_m_s2, want.specific_force_m_s2, "imu {i}");
        assert_eq!(got.angular_rate_rad_s, want.angular_rate_rad_s, "imu {i}");
        assert!(got.temperature_c.is_nan());
    }
    for (i, (got, want)) in mag_samples.iter().zip(&file_mag).enumerate() {
        assert_eq!(
            got.header.sample_ns - offset,
            want.header.sample_ns,
            "mag {i}"
        );
        assert_eq!(got.field_ut, want.field_ut, "mag {i}");
    }
    drop((imu_sub, mag_sub));
    bus.close();
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn an_mcap_log_is_republished_sample_for_sample_with_its_timing() {
    let prefix = unique_prefix("mcap");
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.mcap");
    // Record one second of the simulated IMU with the real logger.
    let record_text = format!(
        "prefix = \"{prefix}\"\nlog_dir = \"{}\"\n\n[[process]]\nname = \"imu\"\nkind = \"imu\"\n\
         rate_hz = 200.0\nsource = \"sim\"\n\n[[process]]\nname = \"logger\"\nkind = \"logger\"\n",
        dir.path().display()
    );
    let record_config = write_config(dir.path(), "record.toml", &record_text);
    let record_config = record_config.to_str().unwrap();
    let logger = Started::spawn(
        "shmfusion-logger",
        &[
            "--config",
            record_config,
            "--name",
            "logger",
            "--duration",
            "1.5",
            "--output",
            log.to_str().unwrap(),
        ],
    );
    std::thread::sleep(Duration::from_millis(200));
    let imu = Started::spawn(
        "shmfusion-imu",
        &[
            "--config",
            record_config,
            "--name",
            "imu",
            "--duration",
            "1",
        ],
    );
    assert!(imu.wait().status.success());
    let out = logger.wait();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let logged = recorded(&log, &Format::Mcap, |r| match r {
        SensorSample::Imu(s) => Some(s),
        _ => None,
    });
    assert!(logged.len() > 150, "{} samples logged", logged.len());

    // Replay it with its original timing into a fresh pipeline.
    let replay_prefix = unique_prefix("mcapr");
    let table = format!(
        "path = \"{}\"\nformat = \"mcap\"\ntiming = \"original\"\nprocess = \"imu\"\nwait_for_subscribers = 1",
        log.display()
    );
    let replay_text = format!(
        "prefix = \"{replay_prefix}\"\nlog_dir = \"{}\"\n\n{}",
        dir.path().display(),
        replay_process("imu", "imu", &table)
    );
    let replay_config = write_config(dir.path(), "replay.toml", &replay_text);
    let replay = Started::spawn(
        "shmfusion-imu",
        &["--config", replay_config.to_str().unwrap(), "--name", "imu"],
    );
    let wait = Duration::from_secs(10);
    assert!(wait_for_service(
        &replay_prefix,
        Channel::Sensor(SensorKind::Imu),
        "imu",
        wait
    ));
    let bus = Bus::open(&replay_prefix, "counter").unwrap();
    let sub = Subscriber::<ImuSample>::create(&bus, "imu").unwrap();
    let replayed = collect(&sub, logged.len(), Duration::from_secs(10));
    let out = replay.stop();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    assert_eq!(replayed.len(), logged.len());
    let offset = replayed[0].header.sample_ns as i128 - logged[0].header.sample_ns as i128;
    for (i, (got, want)) in replayed.iter().zip(&logged).enumerate() {
        // The payload is the logged one, bit for bit; the sample times keep their spacing.
        let mut expected = *want;
        expected.header = got.header;
        assert_eq!(got, &expected, "sample {i}");
        assert_eq!(
            got.header.sample_ns as i128 - want.header.sample_ns as i128,
            offset,
            "sample {i}"
        );
        assert_eq!(got.header.seq, want.header.seq, "sample {i}");
        // Original timing: published at (never before) its new sample time.
        assert!(got.header.publish_ns >= got.header.sample_ns, "sample {i}");
    }
    drop(sub);
    bus.close();
    assert!(
        leftovers(&replay_prefix).is_empty(),
        "{:?}",
        leftovers(&replay_prefix)
    );
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

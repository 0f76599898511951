//! The `[process.replay]`, `[process.serial]` and `[process.i2c]` tables: what they accept, the
//! defaults they fill in, and one test per class of mistake (line, key path, value, message).

use std::path::PathBuf;

use shmfusion_config::{
    Config, ConfigError, DeviceSource, I2cDevice, ReplayFormat, ReplayTiming, Role, SensorSettings,
    SerialFormat,
};

const ORIGIN: &str = "sources.toml";

/// A configuration of one sensor process of `kind` with `source` and the table `body` under
/// `[process.{table}]` (no table when `table` is empty).
fn config(kind: &str, source: &str, table: &str, body: &str) -> String {
    let mut text = format!(
        "prefix = \"t\"\nlog_dir = \"logs\"\n\n[[process]]\nname = \"s\"\nkind = \"{kind}\"\nrate_hz = 100.0\nsource = \"{source}\"\n"
    );
    if !table.is_empty() {
        text.push_str(&format!("\n[process.{table}]\n{body}"));
    }
    text
}

fn sensor(text: &str) -> SensorSettings {
    let config = Config::parse(text, ORIGIN).unwrap_or_else(|e| panic!("{e}\n{text}"));
    // Written back and read again, it is the same configuration.
    let again = Config::parse(&config.to_toml(), ORIGIN)
        .unwrap_or_else(|e| panic!("{e}\n{}", config.to_toml()));
    assert_eq!(again, config);
    match &config.processes[0].role {
        Role::Sensor(s) => s.clone(),
        other => panic!("{other:?}"),
    }
}

fn rejected(text: &str) -> ConfigError {
    match Config::parse(text, ORIGIN) {
        Ok(config) => panic!("accepted: {config:?}\n{text}"),
        Err(e) => e,
    }
}

/// 1-based line of the first occurrence of `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).expect(needle)]
        .matches('\n')
        .count()
        + 1
}

#[track_caller]
fn check(text: &str, needle: &str, key: &str, value: &str, message: &str) {
    let err = rejected(text);
    assert_eq!(err.line, Some(line_of(text, needle)), "{err}");
    assert_eq!(err.key, key, "{err}");
    assert_eq!(err.value, value, "{err}");
    assert!(err.message.contains(message), "{err}");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!(
            "{ORIGIN}:{}: {key} = {value}: ",
            err.line.unwrap()
        )),
        "{shown}"
    );
}

/// A file that exists, to stand for a recording (its content is read by the driver, not by
/// the configuration).
const RECORDING: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/default.toml");

#[test]
fn replay_of_xio_with_defaults() {
    let s = sensor(&config(
        "imu",
        "replay",
        "replay",
        &format!("path = \"{RECORDING}\"\nformat = \"xio\"\n"),
    ));
    let Some(DeviceSource::Replay(r)) = s.device else {
        panic!("{s:?}")
    };
    assert_eq!(r.path, PathBuf::from(RECORDING));
    assert_eq!(r.format, ReplayFormat::Xio);
    assert_eq!(r.timing, ReplayTiming::Original);
    assert_eq!((r.process, r.wait_for_subscribers), (None, 0));
}

#[test]
fn replay_of_device_lines_fast_with_scale_factors() {
    let body = format!(
        "path = \"{RECORDING}\"\nformat = \"device\"\ntiming = \"fast\"\nfast_rate_hz = 5000\n\
         accel_lsb_per_m_s2 = 1690.5\ntime_unit_s = 1e-6\nwait_for_subscribers = 2\n"
    );
    let s = sensor(&config("magnetometer", "replay", "replay", &body));
    let Some(DeviceSource::Replay(r)) = s.device else {
        panic!()
    };
    let ReplayFormat::Device(scale) = r.format else {
        panic!()
    };
    assert_eq!(scale.accel_lsb_per_m_s2, 1690.5);
    assert_eq!(scale.time_unit_s, 1e-6);
    assert_eq!(scale.gyro_lsb_per_deg_s, 131.0);
    assert_eq!(r.timing, ReplayTiming::Fast { rate_hz: 5000.0 });
    assert_eq!(r.wait_for_subscribers, 2);
}

#[test]
fn replay_of_mcap_feeds_any_kind() {
    let body = format!(
        "path = \"{RECORDING}\"\nformat = \"mcap\"\ntiming = \"fast\"\nprocess = \"gnss\"\n"
    );
    let s = sensor(&config("gnss", "replay", "replay", &body));
    let Some(DeviceSource::Replay(r)) = s.device else {
        panic!()
    };
    assert_eq!(r.timing, ReplayTiming::Fast { rate_hz: 2000.0 });
    assert_eq!(r.process.as_deref(), Some("gnss"));
}

#[test]
fn serial_sources() {
    let s = sensor(&config(
        "gnss",
        "serial",
        "serial",
        "path = \"/dev/ttyACM0\"\nformat = \"nmea\"\nbaud = 9600\n",
    ));
    let Some(DeviceSource::Serial(serial)) = s.device else {
        panic!()
    };
    assert_eq!((serial.baud, serial.format), (9600, SerialFormat::Nmea));
    let s = sensor(&config(
        "imu",
        "serial",
        "serial",
        "path = \"/dev/ttyUSB0\"\nformat = \"device\"\ngyro_lsb_per_deg_s = 65.5\n",
    ));
    let Some(DeviceSource::Serial(serial)) = s.device else {
        panic!()
    };
    assert_eq!(serial.baud, 115_200);
    let SerialFormat::Device(scale) = serial.format else {
        panic!()
    };
    assert_eq!(scale.gyro_lsb_per_deg_s, 65.5);
}

#[test]
fn i2c_sources_with_default_and_given_addresses() {
    for (kind, device, expected, address) in [
        ("imu", "mpu6050", I2cDevice::Mpu6050, 0x68),
        ("magnetometer", "hmc5883l", I2cDevice::Hmc5883l, 0x1e),
        ("climate", "bme280", I2cDevice::Bme280, 0x76),
    ] {
        let s = sensor(&config(
            kind,
            "i2c",
            "i2c",
            &format!("bus = \"/dev/i2c-1\"\ndevice = \"{device}\"\n"),
        ));
        let Some(DeviceSource::I2c(i2c)) = s.device else {
            panic!()
        };
        assert_eq!((i2c.device, i2c.address), (expected, address));
    }
    let s = sensor(&config(
        "climate",
        "i2c",
        "i2c",
        "bus = \"/dev/i2c-0\"\ndevice = \"bme280\"\naddress = 0x77\n",
    ));
    let Some(DeviceSource::I2c(i2c)) = s.device else {
        panic!()
    };
    assert_eq!(i2c.address, 0x77);
}

#[test]
fn sim_has_no_table() {
    let s = sensor(&config("imu", "sim", "", ""));
    assert_eq!(s.device, None);
}

#[test]
fn missing_table() {
    let text = config("imu", "replay", "", "");
    check(
        &text,
        "source = ",
        "process[0] (s).source",
        "\"replay\"",
        "needs a [process.replay] table",
    );
}

#[test]
fn table_of_another_source() {
    let text = config(
        "imu",
        "sim",
        "serial",
        "path = \"/dev/ttyUSB0\"\nformat = \"device\"\n",
    );
    check(
        &text,
        "[process.serial]",
        "process[0] (s).serial",
        "[process.serial]",
        "belongs to source = \"serial\"",
    );
}

#[test]
fn missing_path() {
    let text = config("imu", "replay", "replay", "format = \"xio\"\n");
    check(
        &text,
        "[process.replay]",
        "process[0] (s).replay.path",
        "(missing)",
        "required",
    );
}

#[test]
fn unknown_key() {
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\nspeed = 2\n",
    );
    check(
        &text,
        "speed",
        "process[0] (s).replay.speed",
        "2",
        "unknown key in the replay source table",
    );
}

#[test]
fn unknown_format() {
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"rosbag\"\n",
    );
    check(
        &text,
        "format",
        "process[0] (s).replay.format",
        "\"rosbag\"",
        "unknown format `rosbag` (expected xio, device or mcap)",
    );
}

#[test]
fn format_that_holds_no_data_of_the_kind() {
    let text = config(
        "gnss",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\n",
    );
    check(
        &text,
        "format",
        "process[0] (s).replay.format",
        "\"xio\"",
        "an x-io recording holds no gnss data",
    );
    let text = config(
        "imu",
        "serial",
        "serial",
        "path = \"a\"\nformat = \"nmea\"\n",
    );
    check(
        &text,
        "format",
        "process[0] (s).serial.format",
        "\"nmea\"",
        "NMEA holds no imu data",
    );
}

#[test]
fn unknown_timing_and_misplaced_fast_rate() {
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\ntiming = \"slow\"\n",
    );
    check(
        &text,
        "timing",
        "process[0] (s).replay.timing",
        "\"slow\"",
        "expected original or fast",
    );
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\nfast_rate_hz = 100\n",
    );
    check(
        &text,
        "fast_rate_hz",
        "process[0] (s).replay.fast_rate_hz",
        "100",
        "timing = \"fast\" only",
    );
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\ntiming = \"fast\"\nfast_rate_hz = 0\n",
    );
    check(
        &text,
        "fast_rate_hz",
        "process[0] (s).replay.fast_rate_hz",
        "0",
        "positive number of hertz",
    );
}

#[test]
fn scale_factors_are_positive_and_only_for_device_lines() {
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"device\"\nmag_lsb_per_ut = -1\n",
    );
    check(
        &text,
        "mag_lsb_per_ut",
        "process[0] (s).replay.mag_lsb_per_ut",
        "-1",
        "positive",
    );
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\ntime_unit_s = 0.001\n",
    );
    check(
        &text,
        "time_unit_s",
        "process[0] (s).replay.time_unit_s",
        "0.001",
        "format = \"device\" only",
    );
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"device\"\ngyro_lsb_per_deg_s = \"131\"\n",
    );
    check(
        &text,
        "gyro_lsb_per_deg_s",
        "process[0] (s).replay.gyro_lsb_per_deg_s",
        "\"131\"",
        "expected a number, found a string",
    );
}

#[test]
fn process_filter_only_for_mcap() {
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"xio\"\nprocess = \"imu\"\n",
    );
    check(
        &text,
        "process = ",
        "process[0] (s).replay.process",
        "\"imu\"",
        "format = \"mcap\" only",
    );
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"a\"\nformat = \"mcap\"\nwait_for_subscribers = -1\n",
    );
    check(
        &text,
        "wait_for",
        "process[0] (s).replay.wait_for_subscribers",
        "-1",
        "a count from 0 to 16",
    );
}

#[test]
fn bad_baud_rate_and_empty_path() {
    let text = config(
        "gnss",
        "serial",
        "serial",
        "path = \"/dev/ttyS0\"\nformat = \"nmea\"\nbaud = 12345\n",
    );
    check(
        &text,
        "baud",
        "process[0] (s).serial.baud",
        "12345",
        "not a baud rate",
    );
    let text = config(
        "gnss",
        "serial",
        "serial",
        "path = \" \"\nformat = \"nmea\"\n",
    );
    check(
        &text,
        "path",
        "process[0] (s).serial.path",
        "\" \"",
        "must not be empty",
    );
}

#[test]
fn i2c_device_of_another_kind_and_bad_address() {
    let text = config(
        "imu",
        "i2c",
        "i2c",
        "bus = \"/dev/i2c-1\"\ndevice = \"bme280\"\n",
    );
    check(
        &text,
        "device",
        "process[0] (s).i2c.device",
        "\"bme280\"",
        "bme280 is a climate sensor, not imu",
    );
    let text = config(
        "imu",
        "i2c",
        "i2c",
        "bus = \"/dev/i2c-1\"\ndevice = \"l3gd20\"\n",
    );
    check(
        &text,
        "device",
        "process[0] (s).i2c.device",
        "\"l3gd20\"",
        "unknown device",
    );
    let text = config(
        "imu",
        "i2c",
        "i2c",
        "bus = \"/dev/i2c-1\"\ndevice = \"mpu6050\"\naddress = 0x80\n",
    );
    check(
        &text,
        "address",
        "process[0] (s).i2c.address",
        "0x80",
        "not a 7-bit device address",
    );
}

/// x-io's recording: `$SHMFUSION_DATA/xio-fusion/sensor_data.csv`, or in `shared/data` beside
/// an ancestor of this crate.
fn xio_recording() -> Option<PathBuf> {
    const REL: &str = "xio-fusion/sensor_data.csv";
    if let Some(dir) = std::env::var_os("SHMFUSION_DATA") {
        return Some(PathBuf::from(dir).join(REL)).filter(|p| p.is_file());
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared/data").join(REL))
        .find(|p| p.is_file())
}

#[test]
fn the_replay_example_parses() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/xio-replay.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let written = "../../../shared/data/xio-fusion/sensor_data.csv";
    assert!(text.contains(written));
    let beside = std::path::Path::new(path).parent().unwrap().join(written);
    let config = if beside.is_file() {
        Config::load(Some(std::path::Path::new(path))).unwrap_or_else(|e| panic!("{e}"))
    } else {
        // A checkout that is not beside `shared/` (a worktree elsewhere): the example names a
        // file that is not there, which is refused at its line...
        let err = Config::load(Some(std::path::Path::new(path))).unwrap_err();
        assert_eq!(err.line, Some(line_of(&text, written)), "{err}");
        assert!(err.message.contains("cannot read the recording"), "{err}");
        // ...and with the recording where it is, the example is accepted.
        let Some(found) = xio_recording() else {
            eprintln!("x-io's recording not found: only the refusal was checked");
            return;
        };
        let text = text.replace(written, &found.display().to_string());
        Config::parse(&text, path).unwrap_or_else(|e| panic!("{e}"))
    };
    let replays = config
        .sensors()
        .filter(|(_, s)| matches!(s.device, Some(DeviceSource::Replay(_))))
        .count();
    assert_eq!(replays, 2);
}

#[test]
fn a_replay_path_is_relative_to_the_configuration_and_must_exist() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    std::fs::write(dir.path().join("data/x.csv"), "recorded").unwrap();
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"data/x.csv\"\nformat = \"xio\"\n",
    );
    let file = dir.path().join("pipeline.toml");
    std::fs::write(&file, &text).unwrap();
    // Read from elsewhere: the path is still the one beside the configuration.
    let loaded = Config::load(Some(&file)).unwrap_or_else(|e| panic!("{e}"));
    let Role::Sensor(SensorSettings {
        device: Some(DeviceSource::Replay(r)),
        ..
    }) = &loaded.processes[0].role
    else {
        panic!()
    };
    assert_eq!(r.path, dir.path().join("data/x.csv"));
    assert!(r.path.is_absolute());

    // Issue 13: a path that does not exist was accepted, and the driver restart-looped.
    let text = config(
        "imu",
        "replay",
        "replay",
        "path = \"data/gone.csv\"\nformat = \"xio\"\n",
    );
    std::fs::write(&file, &text).unwrap();
    let err = Config::load(Some(&file)).unwrap_err();
    assert_eq!(err.line, Some(line_of(&text, "path = ")), "{err}");
    assert_eq!(err.key, "process[0] (s).replay.path");
    assert!(err.message.contains("gone.csv"), "{err}");
    assert!(err.message.contains("No such file"), "{err}");
    assert!(
        err.to_string()
            .starts_with(&format!("{}:{}: ", file.display(), err.line.unwrap())),
        "{err}"
    );
}

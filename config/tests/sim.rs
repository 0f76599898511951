//! The `[process.sim]` table of simulated sensors and the trajectory scripts it may name.

use std::io::Write;

use shmfusion_config::{Config, Role, SensorKind, SimScenario, DEFAULT_TOML};
use shmfusion_sim::{Preset, Scenario};

const ORIGIN: &str = "config/sim.toml";

fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        DEFAULT_TOML.matches(from).count(),
        1,
        "`{from}` is not unique"
    );
    DEFAULT_TOML.replacen(from, to, 1)
}

/// The imu's sim table, with `to` in place of its first line.
fn imu_sim(to: &str) -> String {
    edit("scenario = \"tilt\"            #", &format!("{to}\n#"))
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

fn rejected(text: &str) -> String {
    match Config::parse(text, ORIGIN) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_default_simulates_every_sensor_without_device_errors() {
    let config = Config::load(None).unwrap();
    for (process, sensor) in config.sensors() {
        assert_eq!(
            sensor.sim.scenario,
            SimScenario::Builtin(Scenario::Tilt),
            "{}",
            process.name
        );
        assert!(!sensor.sim.device_errors);
        assert_eq!(sensor.sim.seed, 1);
        assert_eq!(
            sensor.sim.preset.channel(),
            shmfusion_config::sensor_channel(sensor.kind)
        );
    }
}

#[test]
fn settings_are_read_and_written_back() {
    let text = DEFAULT_TOML
        .replacen("preset = \"mpu6050\"", "preset = \"gemini\"", 1)
        .replacen(
            "scenario = \"tilt\"            #",
            "scenario = \"manoeuvre\" #",
            1,
        )
        .replacen("seed = 1", "seed = 42", 1)
        .replacen(
            "device_errors = false        #",
            "device_errors = true #",
            1,
        );
    let config = Config::parse(&text, ORIGIN).unwrap();
    let Role::Sensor(imu) = &config.process("imu").unwrap().role else {
        panic!()
    };
    assert_eq!(imu.sim.scenario, SimScenario::Builtin(Scenario::Manoeuvre));
    assert_eq!(imu.sim.preset, Preset::Gemini);
    assert_eq!(imu.sim.seed, 42);
    assert!(imu.sim.device_errors);
    let again = Config::parse(&config.to_toml(), ORIGIN).unwrap();
    assert_eq!(again.processes, config.processes);
}

#[test]
fn a_sensor_without_a_sim_table_gets_the_defaults() {
    let text = "prefix = \"p\"\nlog_dir = \"l\"\n[[process]]\nname = \"g\"\nkind = \"gnss\"\nrate_hz = 5\nsource = \"sim\"\n";
    let config = Config::parse(text, ORIGIN).unwrap();
    let Role::Sensor(gnss) = &config.processes[0].role else {
        panic!()
    };
    assert_eq!(gnss.kind, SensorKind::Gnss);
    assert_eq!(gnss.sim.preset, Preset::GnssL1);
    assert_eq!(gnss.sim.scenario, SimScenario::Builtin(Scenario::Tilt));
}

#[test]
fn bad_sim_values_name_their_line_and_key() {
    let cases = [
        ("scenario = \"loop\"", "process[0] (imu).sim.scenario = \"loop\": unknown scenario `loop` (expected static, tilt, straight, manoeuvre, vibration, handheld, handheld-bursts, or a script path ending in .toml)"),
        ("scenario = 3", "process[0] (imu).sim.scenario = 3: expected a string, found an integer"),
        ("speed = 3", "process[0] (imu).sim.speed = 3: unknown key in the sim table (allowed: scenario, preset, seed, device_errors)"),
    ];
    for (line, expected) in cases {
        let text = imu_sim(line);
        let message = rejected(&text);
        let at = line_of(&text, line);
        assert_eq!(message, format!("{ORIGIN}:{at}: {expected}"));
    }
    let text = edit("preset = \"hmc5883l\"", "preset = \"mpu6050\"");
    let at = line_of(
        &text,
        "preset = \"mpu6050\"\nseed = 1\ndevice_errors = false\n\n[[process]]\nname = \"climate\"",
    );
    assert_eq!(
        rejected(&text),
        format!("{ORIGIN}:{at}: process[1] (magnetometer).sim.preset = \"mpu6050\": unknown preset `mpu6050` for a process of kind magnetometer (expected hmc5883l)")
    );
    let text = DEFAULT_TOML.replacen("seed = 1", "seed = -1", 1);
    assert!(rejected(&text)
        .ends_with("process[0] (imu).sim.seed = -1: seed must be a whole number ≥ 0"));
    let text = DEFAULT_TOML.replacen("device_errors = false ", "device_errors = 1 ", 1);
    assert!(rejected(&text).ends_with(
        "process[0] (imu).sim.device_errors = 1: expected true or false, found an integer"
    ));
    let text = edit("rate_hz = 5.0", "rate_hz = 20.0");
    assert_eq!(
        rejected(&text),
        format!("{ORIGIN}:{}: process[4] (gnss).rate_hz = 20.0: a simulated GNSS receiver runs at 1 to 10 Hz", line_of(&text, "rate_hz = 20.0"))
    );
}

#[test]
fn a_script_is_read_relative_to_the_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let mut script = std::fs::File::create(dir.path().join("drive.toml")).unwrap();
    writeln!(script, "[[segment]]\nduration_s = 2\naccel_m_s2 = 1").unwrap();
    let text = imu_sim("scenario = \"drive.toml\"");
    let path = dir.path().join("pipeline.toml");
    std::fs::write(&path, &text).unwrap();
    let config = Config::load(Some(&path)).unwrap();
    let Role::Sensor(imu) = &config.process("imu").unwrap().role else {
        panic!()
    };
    let SimScenario::Script {
        path: script_path,
        trajectory,
    } = &imu.sim.scenario
    else {
        panic!()
    };
    assert_eq!(script_path, &dir.path().join("drive.toml"));
    assert_eq!(trajectory.cycle_s(), 2.0);
    // Written back with the resolved path, it parses from anywhere.
    let again = Config::parse(&config.to_toml(), "<elsewhere>").unwrap();
    assert_eq!(again.processes, config.processes);

    std::fs::write(
        dir.path().join("drive.toml"),
        "[[segment]]\nduration_s = -2\n",
    )
    .unwrap();
    let message = Config::load(Some(&path)).unwrap_err().to_string();
    let drive = dir.path().join("drive.toml");
    assert!(
        message.contains(&format!("sim.scenario = \"drive.toml\": bad trajectory script: {}:2: segment[0].duration_s = -2", drive.display())),
        "{message}"
    );
}

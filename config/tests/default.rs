//! The embedded default: it parses, has the documented processes, and survives a round trip.

use std::io::Write;

use shmfusion_config::{
    Compression, Config, EstimatorMethod, Role, SensorKind, Source, DEFAULT_TOML, EMBEDDED_ORIGIN,
};

fn default() -> Config {
    Config::load(None).expect("the embedded default is valid")
}

#[test]
fn default_has_ten_processes_with_documented_rates() {
    let config = default();
    assert_eq!(config.origin, EMBEDDED_ORIGIN);
    assert_eq!(config.prefix, "shmfusion");
    assert_eq!(config.log_dir, std::path::PathBuf::from("shmfusion-logs"));
    // Five sensor drivers, fusion, controller, health, logger and the live view.
    assert_eq!(config.processes.len(), 10);
    let rate = |name: &str| config.process(name).unwrap().role.rate_hz();
    assert_eq!(rate("imu"), Some(200.0));
    assert_eq!(rate("magnetometer"), Some(50.0));
    assert_eq!(rate("climate"), Some(10.0));
    assert_eq!(rate("ultrasonic"), Some(10.0));
    assert_eq!(rate("gnss"), Some(5.0));
    assert_eq!(rate("fusion"), Some(200.0));
    assert_eq!(rate("controller"), Some(100.0));
    assert_eq!(rate("health"), Some(1.0));
    assert_eq!(rate("logger"), None);
    assert_eq!(rate("foxglove"), None);
    assert!(config.process("nope").is_none());
}

#[test]
fn default_lists_every_sensor_kind_once_simulated() {
    let config = default();
    let kinds: Vec<SensorKind> = config.sensors().map(|(_, s)| s.kind).collect();
    assert_eq!(kinds, SensorKind::all());
    for (process, sensor) in config.sensors() {
        assert_eq!(process.name, sensor.kind.name());
        assert_eq!(process.role.kind_name(), sensor.kind.name());
        assert_eq!(sensor.source, Source::Sim);
    }
}

#[test]
fn default_settings_of_the_other_kinds() {
    let config = default();
    let kinds: Vec<&str> = config
        .processes
        .iter()
        .map(|p| p.role.kind_name())
        .collect();
    let names: Vec<&str> = config.processes.iter().map(|p| p.name.as_str()).collect();
    let expected = [
        "imu",
        "magnetometer",
        "climate",
        "ultrasonic",
        "gnss",
        "fusion",
        "controller",
        "health",
        "logger",
        "foxglove",
    ];
    assert_eq!(kinds, expected);
    assert_eq!(names, expected);
    let Role::Controller(controller) = &config.process("controller").unwrap().role else {
        panic!("controller is a controller");
    };
    assert_eq!(controller.estimator, "mekf");
    let Role::Health(health) = &config.process("health").unwrap().role else {
        panic!("health is health");
    };
    assert_eq!(health.stale_after_periods, 3.0);
    let Role::Logger(logger) = &config.process("logger").unwrap().role else {
        panic!("logger is a logger");
    };
    assert_eq!(logger.compression, Compression::Zstd);
    assert_eq!(logger.chunk_size_bytes, 262_144);
}

#[test]
fn default_time_constant_is_the_noise_optimum() {
    let config = default();
    let (process, estimator) = config.estimator("complementary").unwrap();
    assert_eq!(process.name, "fusion");
    assert_eq!(estimator.rate_hz, 200.0);
    let EstimatorMethod::Complementary(c) = &estimator.method else {
        panic!("complementary is complementary");
    };
    assert_eq!(c.tau_s, None);
    assert_eq!(c.accel_vrw, Some(9.81e-4));
    assert_eq!(c.gyro_arw, Some(1.5961e-4));
    let tau = c.tau_s(9.80665);
    assert_eq!(tau, 9.81e-4 / (9.80665 * 1.5961e-4));
    assert!((tau - 0.626_741_184_719_847).abs() < 1e-12, "{tau}");
}

#[test]
fn default_round_trips_through_to_toml() {
    let config = default();
    let text = config.to_toml();
    let again = Config::parse(&text, EMBEDDED_ORIGIN).expect("to_toml output parses");
    assert_eq!(again, config);
    assert_eq!(again.to_toml(), text);
}

#[test]
fn defaults_are_written_out_and_round_trip() {
    let text = r#"
        prefix = "p"
        log_dir = "/tmp/logs"
        [[process]]
        name = "f"
        kind = "fusion"
        rate_hz = 100
        [[process.estimator]]
        name = "e"
        kind = "complementary"
        accel_vrw = 1e-3
        gyro_arw = 2e-4
        [[process]]
        name = "h"
        kind = "health"
        rate_hz = 2
        [[process]]
        name = "l"
        kind = "logger"
    "#;
    let config = Config::parse(text, "t.toml").unwrap();
    let written = config.to_toml();
    assert!(written.contains("[[process.estimator]]"), "{written}");
    assert!(written.contains("rate_hz = 100.0"), "{written}");
    assert!(written.contains("stale_after_periods = 3.0"), "{written}");
    assert!(written.contains("compression = \"zstd\""), "{written}");
    assert!(written.contains("chunk_size_bytes = 262144"), "{written}");
    assert_eq!(Config::parse(&written, "t.toml").unwrap(), config);
}

#[test]
fn load_reads_a_file_and_names_it_as_origin() {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(DEFAULT_TOML.as_bytes()).unwrap();
    let config = Config::load(Some(file.path())).unwrap();
    assert_eq!(config.origin, file.path().display().to_string());
    assert_eq!(config.processes, default().processes);
}

#[test]
fn equivalent_toml_spellings_are_accepted() {
    // Inline tables, dotted keys and integer rates mean the same as the default's spelling.
    let text = r#"
        prefix = "p"
        log_dir = "logs"
        process = [
            { name = "imu", kind = "imu", rate_hz = 200, source = "sim" },
            { name = "f", kind = "fusion", rate_hz = 1e2, estimator = [
                { name = "e", kind = "complementary", tau_s = 0.3 },
            ] },
        ]
    "#;
    let config = Config::parse(text, "t.toml").unwrap();
    assert_eq!(config.process("imu").unwrap().role.rate_hz(), Some(200.0));
    let dotted = r#"
        prefix = "p"
        log_dir = "logs"
        [[process]]
        name = "f"
        kind = "fusion"
        rate_hz = 100.0
        [[process.estimator]]
        name = "e"
        kind = "complementary"
        rate_hz = 100
        tau_s = 0.3
    "#;
    let other = Config::parse(dotted, "t.toml").unwrap();
    assert_eq!(other.process("f"), config.process("f"));
}

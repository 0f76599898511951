//! The top-level `polling_program`: a `shmfusion plan-rates --json` file the sensors follow.

use std::path::{Path, PathBuf};

use shmfusion_analysis::rates::{parse_rates, plan};
use shmfusion_config::{Config, Role, SensorSettings};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/polling-program.toml");

fn example_text() -> String {
    std::fs::read_to_string(EXAMPLE).unwrap()
}

fn sensor<'a>(config: &'a Config, name: &str) -> &'a SensorSettings {
    match &config.process(name).unwrap().role {
        Role::Sensor(s) => s,
        other => panic!("{name}: {other:?}"),
    }
}

/// A directory with `config.toml` (the example, edited) and `plan.json` planned from `rates`.
struct Setup {
    dir: tempfile::TempDir,
}

impl Setup {
    fn new(rates: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let plan = plan(&parse_rates(rates).unwrap(), &[]).unwrap();
        std::fs::write(
            dir.path().join("plan.json"),
            serde_json::to_string(&plan).unwrap(),
        )
        .unwrap();
        Self { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Loads the example pointed at this directory's plan, with `edits` applied to its text.
    fn load(&self, edits: &[(&str, &str)]) -> Result<Config, String> {
        let mut text = example_text().replace("\"polling-plan.json\"", "\"plan.json\"");
        for (from, to) in edits {
            assert_eq!(text.matches(from).count(), 1, "`{from}` is not unique");
            text = text.replacen(from, to, 1);
        }
        let path = self.path("config.toml");
        std::fs::write(&path, &text).unwrap();
        Config::load(Some(&path)).map_err(|e| e.to_string())
    }
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn the_example_polls_three_sensors_and_leaves_the_gnss_alone() {
    let config = Config::load(Some(Path::new(EXAMPLE))).unwrap();
    let polling = config.polling.as_ref().unwrap();
    assert!(polling.path.is_absolute());
    assert!(polling.path.ends_with("examples/polling-plan.json"));
    assert_eq!(polling.cycle_ns(), 10_000_000);
    assert_eq!(polling.slot_ns(), 2_500_000);
    // Slot table: magnetometer 0, imu 1, climate 2, imu 3, at 400 Hz.
    let expect = [
        ("imu", 200.0, 200.0, vec![2_500_000, 7_500_000]),
        ("magnetometer", 100.0, 100.0, vec![0]),
        ("climate", 50.0, 100.0, vec![5_000_000]),
    ];
    for (name, written, rate, offsets) in expect {
        let s = sensor(&config, name);
        let polled = s.polled.as_ref().unwrap_or_else(|| panic!("{name}"));
        assert_eq!(s.rate_hz, rate, "{name}: the program's mean rate");
        assert_eq!(polled.written_rate_hz, written, "{name}");
        assert_eq!(polled.cycle_ns, 10_000_000);
        assert_eq!(polled.offsets_ns, offsets, "{name}");
        assert_eq!(polled.offsets_ns, polling.offsets_ns(name));
    }
    let gnss = sensor(&config, "gnss");
    assert!(gnss.polled.is_none());
    assert_eq!(gnss.rate_hz, 5.0);
}

#[test]
fn the_fusion_loop_fits_the_cycle() {
    let config = Config::load(Some(Path::new(EXAMPLE))).unwrap();
    let polling = config.polling.as_ref().unwrap();
    // 10 ms cycle: 200 Hz is two ticks a cycle; 150 Hz rounds up to the same; 400 Hz is four.
    assert_eq!(polling.loop_ticks(200.0), (10_000_000, vec![0, 5_000_000]));
    assert_eq!(polling.loop_ticks(150.0), (10_000_000, vec![0, 5_000_000]));
    assert_eq!(polling.loop_ticks(400.0).1.len(), 4);
    assert_eq!(polling.loop_ticks(100.0), (10_000_000, vec![0]));
    // Slower than the cycle: every k-th cycle, never below the rate asked for.
    assert_eq!(polling.loop_ticks(30.0), (30_000_000, vec![0]));
    assert_eq!(polling.loop_ticks(40.0), (20_000_000, vec![0]));
}

#[test]
fn written_back_it_reads_the_same_from_anywhere() {
    let config = Config::load(Some(Path::new(EXAMPLE))).unwrap();
    let text = config.to_toml();
    assert!(text.contains("polling_program = "), "{text}");
    // The rate as written, not the program's: it is the requirement the program is checked by.
    let climate = &text[text.find("name = \"climate\"").unwrap()..];
    assert!(climate.contains("rate_hz = 50.0"), "{text}");
    let again = Config::parse(&text, "<elsewhere>").unwrap();
    assert_eq!(again.polling, config.polling);
    assert_eq!(again.processes, config.processes);
}

#[test]
fn a_sensor_the_program_does_not_know_is_refused() {
    // The planner's default names s1, s2, ... (s2, the 100 Hz one, has the first slot).
    let setup = Setup::new("200,100,50");
    let err = setup.load(&[]).unwrap_err();
    let line = line_of(&example_text(), "polling_program");
    let file = setup.path("config.toml");
    assert!(
        err.starts_with(&format!(
            "{}:{line}: polling_program = \"plan.json\": the program polls `s2`, which is no \
             process of this configuration (sensor processes: imu, magnetometer, climate, gnss); \
             plan with their names: shmfusion plan-rates --rates imu=RATE,",
            file.display()
        )),
        "{err}"
    );
    let setup = Setup::new("imu=200,fusion=100");
    let err = setup.load(&[]).unwrap_err();
    assert!(
        err.contains("the program polls `fusion`, a process of kind fusion, not a sensor"),
        "{err}"
    );
}

#[test]
fn a_program_slower_than_a_sensor_rate_is_refused_at_that_rate() {
    let setup = Setup::new("imu=200,magnetometer=100,climate=50");
    // The imu asks for 400 Hz now; the plan was made for 200.
    let err = setup
        .load(&[("rate_hz = 200.0                #", "rate_hz = 400.0 #")])
        .unwrap_err();
    let line = line_of(&example_text(), "rate_hz = 200.0                #");
    assert!(
        err.starts_with(&format!(
            "{}:{line}: process[0] (imu).rate_hz = 400.0: the polling program ",
            setup.path("config.toml").display()
        )),
        "{err}"
    );
    assert!(
        err.ends_with(
            "polls `imu` at worst every 5.0000 ms, longer than its period 2.5000 ms: plan again \
             with imu=400"
        ),
        "{err}"
    );
    // Faster than asked is what the planner may choose (the climate sensor above).
    assert!(setup
        .load(&[("rate_hz = 200.0                #", "rate_hz = 150.0 #")])
        .is_ok());
}

#[test]
fn a_source_that_cannot_be_polled_is_refused() {
    let setup = Setup::new("imu=200,magnetometer=100,climate=50");
    let serial =
        "source = \"serial\"\n[process.serial]\npath = \"/dev/ttyUSB0\"\nformat = \"device\"\n";
    let err = setup
        .load(&[(
            "rate_hz = 100.0\nsource = \"sim\"\n",
            &format!("rate_hz = 100.0\n{serial}"),
        )])
        .unwrap_err();
    assert!(
        err.contains(
            "polling_program = \"plan.json\": the program polls `magnetometer`, whose source is \
             serial: a serial device sends each line when it chooses, so it cannot take slots; \
             plan without it (it keeps its own timing)"
        ),
        "{err}"
    );
    // Planned without it, the serial magnetometer keeps its own timing.
    let setup = Setup::new("imu=200,climate=50");
    let config = setup
        .load(&[(
            "rate_hz = 100.0\nsource = \"sim\"\n",
            &format!("rate_hz = 100.0\n{serial}"),
        )])
        .unwrap();
    assert!(sensor(&config, "magnetometer").polled.is_none());
    assert!(sensor(&config, "imu").polled.is_some());
}

#[test]
fn bad_files_and_values_are_located() {
    let setup = Setup::new("imu=200,magnetometer=100,climate=50");
    let key = "polling_program = \"polling-plan.json\"   # relative to this file";
    let line = line_of(&example_text(), key);
    let file = setup.path("config.toml");
    let missing = setup.path("nope.json");
    let cases: [(&str, String); 4] = [
        (
            "polling_program = \"nope.json\"",
            format!(
                "{}:{line}: polling_program = \"nope.json\": bad polling program: {}: cannot read: ",
                file.display(),
                missing.display()
            ),
        ),
        (
            "polling_program = \"config.toml\"",
            format!(
                "{}:{line}: polling_program = \"config.toml\": bad polling program: {}: not a \
                 plan-rates output: ",
                file.display(),
                setup.path("config.toml").display()
            ),
        ),
        (
            "polling_program = 3",
            format!(
                "{}:{line}: polling_program = 3: expected a string, found an integer",
                file.display()
            ),
        ),
        (
            "polling_program = \"\"",
            format!(
                "{}:{line}: polling_program = \"\": must name a plan-rates JSON file",
                file.display()
            ),
        ),
    ];
    for (value, expected) in cases {
        let text = example_text().replacen(key, value, 1);
        std::fs::write(&file, text).unwrap();
        let err = Config::load(Some(&file)).unwrap_err().to_string();
        assert!(err.starts_with(&expected), "{err}\nexpected: {expected}");
    }
    // A program whose slot table is inconsistent names the slot.
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(setup.path("plan.json")).unwrap()).unwrap();
    json["program"][2]["time_s"] = serde_json::json!(0.001);
    std::fs::write(setup.path("plan.json"), json.to_string()).unwrap();
    let err = setup.load(&[]).unwrap_err();
    assert!(
        err.contains("bad polling program: ")
            && err.contains("program[2]: time_s 0.001 is not slot 2"),
        "{err}"
    );
}

#[test]
fn a_simulated_gnss_is_polled_only_at_its_rates() {
    let setup = Setup::new("imu=200,gnss=5");
    let err = setup.load(&[]).unwrap_err();
    // 200 and 5 Hz plan as one cycle of two slots at 400 Hz: the GNSS would run at 200 Hz.
    assert!(
        err.contains(
            "the program polls the simulated GNSS receiver `gnss` at 200 Hz; it runs at 1 to 10 Hz"
        ),
        "{err}"
    );
}

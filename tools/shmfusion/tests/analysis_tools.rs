//! The analysis subcommands run as a user runs them: on the dissertation's tables shipped in
//! tools/analysis/data, on generated noise, and on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use shmfusion_analysis::rates::PollingProgram;

fn shmfusion(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shmfusion"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shmfusion")
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../analysis/data")
        .join(name)
        .display()
        .to_string()
}

fn stdout(output: &Output) -> String {
    assert!(
        output.status.success(),
        "status {:?}, stderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout.clone()).unwrap()
}

/// The printed block as TOML, and its `[process.calibration.<sensor>]` table.
fn calibration(sensor: &str, extra: &[&str]) -> toml::Table {
    let file = match sensor {
        "accel" => data("accel_table_6_3.csv"),
        "gyro" => data("gyro_table_T1.csv"),
        _ => data("mag_table_6_9.csv"),
    };
    let mut args = vec!["calibrate", sensor, "--input", &file];
    args.extend_from_slice(extra);
    let text = stdout(&shmfusion(&args));
    let document: toml::Table = text.parse().unwrap_or_else(|e| panic!("{e}\n{text}"));
    let table = document["process"]["calibration"][sensor]
        .as_table()
        .unwrap()
        .clone();
    let mut keys: Vec<&String> = table.keys().collect();
    keys.sort();
    let expected: &[&str] = if sensor == "gyro" {
        &["b", "k", "lsb_per_unit", "u0"]
    } else {
        &["k", "lsb_per_unit", "u0"]
    };
    assert_eq!(keys, expected, "{text}");
    table
}

fn matrix(table: &toml::Table, key: &str) -> Vec<Vec<f64>> {
    table[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect()
        })
        .collect()
}

fn vector(table: &toml::Table, key: &str) -> Vec<f64> {
    table[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect()
}

fn close(got: f64, want: f64, tolerance: f64) {
    assert!(
        (got - want).abs() <= tolerance,
        "{got} vs {want} (±{tolerance})"
    );
}

#[test]
fn calibrate_accel_reproduces_table_6_4() {
    let table = calibration("accel", &[]);
    let k = matrix(&table, "k");
    let want = [
        [1664.23808, -3.47608, 81.20764],
        [8.66105, 1675.29647, 12.14204],
        [-79.59452, -22.20122, 1701.61761],
    ];
    for (row, want_row) in k.iter().zip(want) {
        for (got, want) in row.iter().zip(want_row) {
            close(*got, want, 6e-6);
        }
    }
    for (got, want) in vector(&table, "u0")
        .iter()
        .zip([5.96038, 212.38231, 827.47479])
    {
        close(*got, want, 6e-6);
    }
    close(
        table["lsb_per_unit"].as_float().unwrap(),
        16384.0 / 9.80665,
        1e-9,
    );
    let table = calibration("accel", &["--lsb-per-unit", "1670"]);
    assert_eq!(table["lsb_per_unit"].as_float(), Some(1670.0));
}

#[test]
fn calibrate_gyro_uses_the_corrected_regression() {
    let table = calibration("gyro", &[]);
    let per_rad = 180.0 / std::f64::consts::PI;
    let k = matrix(&table, "k");
    close(k[0][0], -132.253176 * per_rad, 5e-6 * per_rad);
    close(k[1][1], -130.280250 * per_rad, 5e-6 * per_rad);
    close(k[2][2], -130.407271 * per_rad, 5e-6 * per_rad);
    assert_eq!(k[2][0], 0.0);
    let u0 = vector(&table, "u0");
    // X and Y have no static data in the digest: their u0 is the rate-table intercept.
    close(u0[0], -273.98203, 5e-6);
    close(u0[1], 220.306808, 5e-6);
    close(u0[2], -116.683548, 5e-7);
    let b = matrix(&table, "b");
    close(b[2][1], 0.0252895, 5e-8);
    close(b[2][2], 0.0578701, 5e-8);
    assert_eq!(b[0], [0.0, 0.0, 0.0]);
}

#[test]
fn calibrate_gyro_output_says_what_is_missing() {
    let text = stdout(&shmfusion(&[
        "calibrate",
        "gyro",
        "--input",
        &data("gyro_table_T1.csv"),
    ]));
    assert!(text.contains(
        "# axis x: no rate-table data about the other axes, so its cross-axis k terms are 0"
    ));
    assert!(text.contains("# axis y: no static stage"));
}

#[test]
fn calibrate_mag_reproduces_table_6_10() {
    let table = calibration("mag", &[]);
    let k = matrix(&table, "k");
    // Table 6.10 per nT at the digest's full precision, here per µT.
    close(k[0][0], 11.9726, 5e-4);
    close(k[1][1], 12.8809, 5e-4);
    close(k[1][2], -1.89259, 5e-5);
    close(k[2][2], 8.78491, 5e-5);
    close(k[0][1], -0.059333, 5e-6);
    close(k[0][2], -0.11079, 5e-5);
    close(k[1][0], -0.10709, 5e-5);
    close(k[2][0], -0.26362, 5e-5);
    close(k[2][1], -0.34507, 5e-5);
    for (got, want) in vector(&table, "u0")
        .iter()
        .zip([8.103645, -345.34068, 134.685883])
    {
        close(*got, want, 5e-6);
    }
    close(table["lsb_per_unit"].as_float().unwrap(), 10.9, 1e-12);
}

/// Runs a command expected to refuse its input; gives stderr.
fn refused(args: &[&str]) -> String {
    let output = shmfusion(args);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {output:?}");
    assert!(output.stdout.is_empty());
    String::from_utf8(output.stderr).unwrap()
}

#[test]
fn bad_inputs_name_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    let f = write("a.csv", "position,ux,uy,uz\n1,1,2,3\n2,1,x,3\n");
    assert!(
        refused(&["calibrate", "accel", "--input", &f]).contains(&format!(
            "{f}:3: field `uy`: expected a finite number, got `x`"
        ))
    );
    let f = write("b.csv", "position,ux,uy\n1,1,2\n");
    assert!(refused(&["calibrate", "accel", "--input", &f]).contains("field `uz`: missing column"));
    let f = write("c.csv", "position,ux,uy,uz\n1,1,2,3\n2,1,2,3\n");
    assert!(refused(&["calibrate", "accel", "--input", &f]).contains("too few positions"));
    // Positions 6 and 8 swapped for copies of 1: K loses its x column.
    let mut singular = String::from("position,ux,uy,uz\n");
    for p in 1..=8 {
        let row = if p == 6 || p == 8 {
            "0,0,100"
        } else {
            ["0,0,100", "0,-100,0", "0,0,-100", "0,100,0"][(p - 1) % 4]
        };
        singular.push_str(&format!("{p},{row}\n"));
    }
    let f = write("d.csv", &singular);
    assert!(refused(&["calibrate", "accel", "--input", &f]).contains("singular"));
    let f = write(
        "g.csv",
        "stage,axis,rate_dps,position,u\nrate,x,10,,1\nrate,x,ten,,2\n",
    );
    assert!(refused(&["calibrate", "gyro", "--input", &f])
        .contains(&format!("{f}:3: field `rate_dps`")));
    let f = write("m.csv", "orientation,angle_deg,ux,uy,uz\na,0,1,2,3\n");
    assert!(refused(&["calibrate", "mag", "--input", &f]).contains("orientation a needs angle 90"));
    let missing = dir.path().join("none.csv").display().to_string();
    assert!(refused(&["calibrate", "mag", "--input", &missing]).contains("cannot open"));
    let f = write("n.csv", "t,v\n0,1\n1,2\n");
    assert!(
        refused(&["allan", "--input", &f, "--column", "w", "--rate", "1"])
            .contains("field `w`: missing column")
    );
    assert!(refused(&["allan", "--input", &f, "--column", "v"])
        .contains("give --rate HZ or --time-column NAME"));
    assert!(
        refused(&["allan", "--input", &f, "--column", "v", "--rate", "1"]).contains("too short")
    );
    assert!(
        refused(&["allan", "--input", &f, "--column", "v", "--rate", "1", "--plot", "x.pdf"])
            .contains(".svg or .png")
    );
    let f = write("l.csv", "sensor,a1,a2\nimu,100,\nbaro,,-1\n");
    assert!(refused(&["plan-rates", "--links", &f]).contains(&format!(
        "{f}:3: field `a2`: a link rate cannot be negative"
    )));
    assert!(refused(&["plan-rates", "--rates", "15,0"]).contains("item 2"));
}

/// Deterministic Gaussian noise (splitmix64 + Box–Muller): the test needs reproducible data,
/// not a statistics-grade generator.
fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u1, u2) = (uniform().max(1e-300), uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        })
        .collect()
}

/// White noise N = 0.02/√Hz plus a rate random walk K = 2e-3/√s on a 0.3 offset, 100 Hz.
fn noise_csv(dir: &Path, n: usize) -> PathBuf {
    let rate: f64 = 100.0;
    let white = gaussian(n, 7);
    let walk = gaussian(n, 11);
    let mut bias = 0.0;
    let mut text = String::from("time_s,gyro_z\n");
    for i in 0..n {
        bias += 2e-3 / rate.sqrt() * walk[i];
        let y = 0.3 + 0.02 * rate.sqrt() * white[i] + bias;
        text.push_str(&format!("{:.4},{y:?}\n", i as f64 / rate));
    }
    let path = dir.join("noise.csv");
    std::fs::write(&path, text).unwrap();
    path
}

fn json(output: &Output) -> serde_json::Value {
    serde_json::from_str(&stdout(output)).unwrap()
}

fn floats(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn allan_json_shape_and_fit() {
    let dir = tempfile::tempdir().unwrap();
    let csv = noise_csv(dir.path(), 30_000);
    let csv = csv.to_str().unwrap();
    let value = json(&shmfusion(&[
        "allan", "--input", csv, "--column", "gyro_z", "--rate", "100", "--json",
    ]));
    let mut keys: Vec<&String> = value.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        ["adev", "b", "k", "min_var", "n", "tau_opt_s", "tau_s"]
    );
    let n = value["n"].as_f64().unwrap();
    assert!((n / 0.02 - 1.0).abs() < 0.05, "N = {n}");
    let tau = floats(&value["tau_s"]);
    assert_eq!(tau[0], 0.01);
    assert!(*tau.last().unwrap() <= 300.0 / 4.0);
    // The rate from the time column gives the same τ (to the rounding of the printed times).
    let from_time = json(&shmfusion(&[
        "allan", "--input", csv, "--column", "gyro_z", "--json",
    ]));
    let tau_t = floats(&from_time["tau_s"]);
    assert!((tau_t[0] - 0.01).abs() < 1e-9);
    // R and Q only when asked.
    let both = json(&shmfusion(&[
        "allan", "--input", csv, "--column", "gyro_z", "--rate", "100", "--json", "--fit-r",
        "--fit-q",
    ]));
    assert!(both["r"].is_number() && both["q"].is_number());
    // The seed's estimator: K = ⌊N/M⌋ clusters, M ≤ N/2.
    let seed = json(&shmfusion(&[
        "allan",
        "--input",
        csv,
        "--column",
        "gyro_z",
        "--rate",
        "100",
        "--json",
        "--non-overlapping",
    ]));
    let seed_tau = floats(&seed["tau_s"]);
    assert!(*seed_tau.last().unwrap() <= 150.0 && seed_tau.len() > tau.len());
    let seed_adev = floats(&seed["adev"]);
    let adev = floats(&value["adev"]);
    // Same white noise, so the two agree closely at short τ.
    assert!((seed_adev[0] / adev[0] - 1.0).abs() < 0.02);
}

#[test]
fn allan_plot_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = noise_csv(dir.path(), 20_000);
    for name in ["allan.svg", "allan.png"] {
        let plot = dir.path().join(name);
        let output = shmfusion(&[
            "allan",
            "--input",
            csv.to_str().unwrap(),
            "--column",
            "gyro_z",
            "--rate",
            "100",
            "--plot",
            plot.to_str().unwrap(),
        ]);
        let text = stdout(&output);
        assert!(text.contains("optimal averaging time"), "{text}");
        let bytes = std::fs::read(&plot).unwrap();
        if name.ends_with(".svg") {
            let svg = String::from_utf8(bytes).unwrap();
            assert!(
                svg.contains("<svg") && svg.contains("fit (eq. 3.81)") && svg.contains("N term")
            );
        } else {
            assert_eq!(&bytes[1..4], b"PNG");
        }
    }
}

#[test]
fn allan_matches_allantools_oadev() {
    if Command::new("python3").arg("--version").output().is_err() {
        println!("SKIPPED allan_matches_allantools_oadev: python3 is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let csv = noise_csv(dir.path(), 30_000);
    let csv = csv.to_str().unwrap();
    let ours = json(&shmfusion(&[
        "allan", "--input", csv, "--column", "gyro_z", "--rate", "100", "--json",
    ]));
    let tau = floats(&ours["tau_s"]);
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../analysis/scripts/oadev_reference.py");
    let output = Command::new("python3")
        .arg(script)
        .args([csv, "gyro_z", "100", &serde_json::to_string(&tau).unwrap()])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "allantools reference failed (pip install allantools): {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let reference: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let (ref_tau, ref_adev) = (floats(&reference["tau_s"]), floats(&reference["adev"]));
    assert_eq!(ref_tau.len(), tau.len());
    for ((t, a), (rt, ra)) in tau
        .iter()
        .zip(floats(&ours["adev"]))
        .zip(ref_tau.iter().zip(ref_adev))
    {
        assert!((t / rt - 1.0).abs() < 1e-12, "τ {t} vs {rt}");
        assert!((a / ra - 1.0).abs() < 1e-9, "τ {t}: {a} vs allantools {ra}");
    }
}

#[test]
fn plan_rates_json_and_program() {
    let output = shmfusion(&[
        "plan-rates",
        "--rates",
        "15,25,27,31,35,40,60",
        "--json",
        "--f-min",
        "16,16.5,17,18,19",
    ]);
    let text = stdout(&output);
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut keys: Vec<&String> = value.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(keys, ["best", "f_sum_hz", "program", "variants"]);
    assert_eq!(value["f_sum_hz"], 233.0);
    let mut variant_keys: Vec<&String> = value["best"].as_object().unwrap().keys().collect();
    variant_keys.sort();
    assert_eq!(
        variant_keys,
        [
            "f_min_hz",
            "f_sum1_hz",
            "f_sum2_hz",
            "k_d2",
            "l_sum",
            "polls",
            "ratio1"
        ]
    );
    assert_eq!(value["best"]["f_min_hz"], 31.0);
    assert_eq!(value["best"]["f_sum2_hz"], 310.0);
    // Table 4.1 row 6 (f_min 18): its l_Σ and f_Σ1.
    let row6 = value["variants"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["f_min_hz"] == 18.0)
        .unwrap();
    assert_eq!(row6["l_sum"], 16);
    assert_eq!(row6["f_sum1_hz"], 288.0);
    let program = PollingProgram::from_plan_json(&text).unwrap();
    assert_eq!(program.slots.len(), 10);
    assert_eq!(program.tick_hz, 310.0);
    assert_eq!(program.slots.iter().filter(|s| *s == "s7").count(), 2);
}

#[test]
fn plan_rates_from_links_takes_the_largest_per_sensor() {
    let text = stdout(&shmfusion(&[
        "plan-rates",
        "--links",
        &data("rates_table_4_1_links.csv"),
        "--json",
    ]));
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["f_sum_hz"], 233.0);
    assert_eq!(value["best"]["f_sum2_hz"], 310.0);
    let human = stdout(&shmfusion(&[
        "plan-rates",
        "--links",
        &data("rates_table_4_1_links.csv"),
    ]));
    assert!(
        human.contains("altimeter=60") && human.contains("<- best"),
        "{human}"
    );
}

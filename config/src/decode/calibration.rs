//! The fusion process's sensor calibration, `[process.calibration.accel|gyro|mag]`:
//!
//! ```toml
//! [process.calibration.accel]   # U = K·a + U0; applied as a = K⁻¹(U − U0)
//! lsb_per_unit = 1670.0          # nominal scale the driver used (LSB per m/s²)
//! k = [[kx, kxy, kxz], [kyx, ky, kyz], [kzx, kzy, kz]]   # LSB per m/s²
//! u0 = [ux0, uy0, uz0]           # LSB
//! [process.calibration.gyro]    # U = K·ω + U0 + B·a (eq. 6.7)
//! lsb_per_unit = ...; k = ... (LSB per rad/s); u0 = ...; b = ... (LSB per m/s²)
//! [process.calibration.mag]     # U = K·T + U0
//! lsb_per_unit = ...; k = ... (LSB per µT); u0 = ...
//! ```
//!
//! or `preset = "seed"` in a table instead of the numbers: the dissertation's tables (the
//! estimators crate's `calibration::seed`). An absent table means no correction (the data is
//! already calibrated). The numbers stay plain here; the fusion daemon builds its models from
//! them. A K that cannot be inverted is refused here, with its file, line and key.

use toml::de::DeValue;
use toml::Spanned;

use crate::decode::fields::{value_number, Field, Result, Section};
use crate::model::{CalibrationSettings, LinearCalibration, SensorCalibration};

/// The sensors a calibration table can name, with the units of their K.
const SENSORS: [(&str, &str); 3] = [
    ("accel", "LSB per m/s²"),
    ("gyro", "LSB per rad/s"),
    ("mag", "LSB per µT"),
];

/// The accepted presets.
const PRESETS: [&str; 1] = ["seed"];

/// Relative determinant below which K counts as singular: |det K| / Π‖row‖.
const SINGULAR_RELATIVE_DETERMINANT: f64 = 1e-9;

/// Reads the fusion process's `calibration` table.
pub(crate) fn calibration_settings(table: &Section<'_>) -> Result<CalibrationSettings> {
    let names: Vec<&str> = SENSORS.iter().map(|(name, _)| *name).collect();
    table.deny_unknown(&names, "the calibration table")?;
    let mut settings = CalibrationSettings::default();
    for (name, unit) in SENSORS {
        let Some(sensor) = table.table(name)? else {
            continue;
        };
        let calibration = sensor_calibration(&sensor, name, unit)?;
        match name {
            "accel" => settings.accel = Some(calibration),
            "gyro" => settings.gyro = Some(calibration),
            _ => settings.mag = Some(calibration),
        }
    }
    Ok(settings)
}

fn sensor_calibration(table: &Section<'_>, sensor: &str, unit: &str) -> Result<SensorCalibration> {
    let keys: &[&str] = if sensor == "gyro" {
        &["preset", "lsb_per_unit", "k", "u0", "b"]
    } else {
        &["preset", "lsb_per_unit", "k", "u0"]
    };
    let what = format!("the {sensor} calibration table");
    table.deny_unknown(keys, &what)?;
    if let Some((field, preset)) = table.string("preset")? {
        if !PRESETS.contains(&preset) {
            return Err(field.error(
                &table.doc,
                format!(
                    "unknown preset `{preset}` (expected {})",
                    PRESETS.join(" or ")
                ),
            ));
        }
        if let Some(number) = keys[1..].iter().find_map(|key| table.get(key)) {
            return Err(number.error(
                &table.doc,
                "give either preset or the numbers (lsb_per_unit, k, u0), not both",
            ));
        }
        return Ok(SensorCalibration::Seed);
    }
    let why = format!("for {what} (or preset = \"seed\")");
    let (field, lsb_per_unit) = table.required_number("lsb_per_unit", &why)?;
    if !lsb_per_unit.is_finite() || lsb_per_unit == 0.0 {
        return Err(field.error(&table.doc, "the scale must be a finite, non-zero number"));
    }
    let k_field = table
        .get("k")
        .ok_or_else(|| table.missing("k", format!("required {why}: a 3×3 matrix, {unit}")))?;
    let k = matrix(table, &k_field)?;
    check_invertible(table, &k_field, &k)?;
    let u0_field = table
        .get("u0")
        .ok_or_else(|| table.missing("u0", format!("required {why}: 3 offsets, LSB")))?;
    let u0 = vector(table, &u0_field)?;
    let b = match table.get("b") {
        Some(field) => Some(matrix(table, &field)?),
        None => None,
    };
    Ok(SensorCalibration::Linear(LinearCalibration {
        lsb_per_unit,
        k,
        u0,
        b,
    }))
}

/// The elements of an array value, or an error naming the shape expected.
fn elements<'a>(
    table: &Section<'_>,
    field: &Field<'_>,
    value: &'a Spanned<DeValue<'a>>,
    expected: &str,
) -> Result<&'a [Spanned<DeValue<'a>>]> {
    match value.get_ref() {
        DeValue::Array(items) if items.len() == 3 => Ok(items.as_ref()),
        _ => Err(field.error(&table.doc, format!("expected {expected}"))),
    }
}

fn row(
    table: &Section<'_>,
    field: &Field<'_>,
    value: &Spanned<DeValue<'_>>,
    expected: &str,
) -> Result<[f64; 3]> {
    let items = elements(table, field, value, expected)?;
    let mut out = [0.0; 3];
    for (slot, item) in out.iter_mut().zip(items) {
        match value_number(item.get_ref()) {
            Some(x) if x.is_finite() => *slot = x,
            _ => {
                return Err(
                    field.error(&table.doc, format!("expected {expected} of finite numbers"))
                )
            }
        }
    }
    Ok(out)
}

fn vector(table: &Section<'_>, field: &Field<'_>) -> Result<[f64; 3]> {
    row(table, field, field.value, "an array of 3 numbers")
}

fn matrix(table: &Section<'_>, field: &Field<'_>) -> Result<[[f64; 3]; 3]> {
    let expected = "a 3×3 matrix, [[a, b, c], [d, e, f], [g, h, i]]";
    let rows = elements(table, field, field.value, expected)?;
    let mut out = [[0.0; 3]; 3];
    for (slot, value) in out.iter_mut().zip(rows) {
        *slot = row(table, field, value, expected)?;
    }
    Ok(out)
}

fn determinant(k: &[[f64; 3]; 3]) -> f64 {
    k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1])
        - k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0])
        + k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0])
}

fn check_invertible(table: &Section<'_>, field: &Field<'_>, k: &[[f64; 3]; 3]) -> Result<()> {
    let scale: f64 = k
        .iter()
        .map(|r| r.iter().map(|x| x * x).sum::<f64>().sqrt())
        .product();
    let det = determinant(k);
    let relative = det.abs() / scale;
    // Not finite (an overflowing K) counts as singular too.
    if scale == 0.0 || !relative.is_finite() || relative < SINGULAR_RELATIVE_DETERMINANT {
        return Err(field.error(
            &table.doc,
            format!("K is singular (determinant {det:e}); the correction needs K⁻¹"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::{CalibrationSettings, Config, Role, SensorCalibration};

    const HEAD: &str = "prefix = \"t\"\nlog_dir = \"l\"\n[[process]]\nname = \"fusion\"\nkind = \"fusion\"\nrate_hz = 100.0\n";

    fn parse(tail: &str) -> std::result::Result<CalibrationSettings, crate::ConfigError> {
        // The estimator comes after the tail so that the tail's line numbers stay put.
        let text = format!(
            "{HEAD}{tail}\n[[process.estimator]]\nname = \"c\"\nkind = \"complementary\"\ntau_s = 0.5\n"
        );
        let config = Config::parse(&text, "cal.toml")?;
        let fusion = config.processes.iter().find_map(|p| match &p.role {
            Role::Fusion(f) => Some(f.calibration.clone()),
            _ => None,
        });
        Ok(fusion.expect("a fusion process"))
    }

    #[test]
    fn numbers_and_presets_are_read() {
        let c = parse(
            "[process.calibration.accel]\nlsb_per_unit = 1670.0\nk = [[1664.2, -3.5, 81.2], [8.7, 1675.3, 12.1], [-79.6, -22.2, 1701.6]]\nu0 = [5.96, 212.38, 827.47]\n\
             [process.calibration.gyro]\npreset = \"seed\"\n",
        )
        .unwrap();
        let Some(SensorCalibration::Linear(accel)) = &c.accel else {
            panic!("{c:?}")
        };
        assert_eq!(accel.k[2], [-79.6, -22.2, 1701.6]);
        assert_eq!(accel.u0, [5.96, 212.38, 827.47]);
        assert_eq!(accel.b, None);
        assert_eq!(c.gyro, Some(SensorCalibration::Seed));
        assert_eq!(c.mag, None);
        assert!(parse("").unwrap().is_empty());
    }

    #[test]
    fn bad_tables_name_file_line_and_key() {
        let singular = parse(
            "[process.calibration.mag]\nlsb_per_unit = 10.9\nk = [[1, 2, 3], [2, 4, 6], [0, 0, 1]]\nu0 = [0, 0, 0]\n",
        )
        .unwrap_err();
        assert_eq!(singular.line, Some(9), "{singular}");
        assert_eq!(singular.key, "process[0] (fusion).calibration.mag.k");
        assert!(
            singular.to_string().starts_with("cal.toml:9: "),
            "{singular}"
        );
        assert!(singular.message.contains("singular"));

        let short = parse("[process.calibration.accel]\nlsb_per_unit = 1.0\nk = [[1, 0], [0, 1]]\nu0 = [0, 0, 0]\n").unwrap_err();
        assert_eq!(
            (short.line, short.key.as_str()),
            (Some(9), "process[0] (fusion).calibration.accel.k")
        );

        let missing = parse("[process.calibration.accel]\nlsb_per_unit = 1.0\nk = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n").unwrap_err();
        assert_eq!(missing.key, "process[0] (fusion).calibration.accel.u0");

        let both =
            parse("[process.calibration.gyro]\npreset = \"seed\"\nu0 = [0, 0, 0]\n").unwrap_err();
        assert_eq!(
            (both.line, both.key.as_str()),
            (Some(9), "process[0] (fusion).calibration.gyro.u0")
        );

        let unknown = parse("[process.calibration.accel]\npreset = \"factory\"\n").unwrap_err();
        assert!(unknown.message.contains("unknown preset"), "{unknown}");

        let b_on_accel =
            parse("[process.calibration.accel]\npreset = \"seed\"\nb = 1\n").unwrap_err();
        assert!(b_on_accel.message.contains("unknown key"), "{b_on_accel}");

        let zero_scale = parse("[process.calibration.mag]\nlsb_per_unit = 0\nk = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\nu0 = [0, 0, 0]\n").unwrap_err();
        assert_eq!(
            zero_scale.key,
            "process[0] (fusion).calibration.mag.lsb_per_unit"
        );

        let text = parse("[process.calibration.mag]\nlsb_per_unit = 1\nk = [[1, 0, 0], [0, 'x', 0], [0, 0, 1]]\nu0 = [0, 0, 0]\n").unwrap_err();
        assert!(text.message.contains("finite numbers"), "{text}");
    }

    #[test]
    fn calibration_survives_a_round_trip() {
        let text = format!(
            "{HEAD}[process.calibration.gyro]\nlsb_per_unit = 7505.7\nk = [[-7577.4, 0, 0], [0, -7464.4, 0], [0, 0, -7471.7]]\nu0 = [-260.29, 225.42, -116.68]\nb = [[0.0057, 0, -0.0216], [0.0492, 0.0592, 0], [0, 0.0253, 0.0579]]\n\
             [process.calibration.mag]\npreset = \"seed\"\n\
             [[process.estimator]]\nname = \"c\"\nkind = \"complementary\"\ntau_s = 0.5\n"
        );
        let config = Config::parse(&text, "cal.toml").unwrap();
        let again = Config::parse(&config.to_toml(), "again.toml").unwrap();
        assert_eq!(config.processes, again.processes);
    }
}

//! The planner's inputs: per-sensor rates (`--rates`), or per-link rates in a sensor×actuator
//! matrix (`--links`), of which each sensor takes the largest (4.49).

use std::io::Read;

use crate::input::{CsvTable, InputError};

/// A sensor and the rate it must be polled at.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    pub name: String,
    pub rate_hz: f64,
}

/// `15,25,27` or `accel=15,gyro=25`: unnamed sensors are called s1, s2, … by position.
pub fn parse_rates(list: &str) -> Result<Vec<Sensor>, String> {
    let mut sensors = Vec::new();
    for (i, item) in list.split(',').map(str::trim).enumerate() {
        let (name, value) = match item.split_once('=') {
            Some((name, value)) => (name.trim().to_string(), value.trim()),
            None => (format!("s{}", i + 1), item),
        };
        let rate = value
            .parse::<f64>()
            .ok()
            .filter(|f| f.is_finite() && *f > 0.0)
            .ok_or_else(|| {
                format!(
                    "--rates: item {} (`{item}`): expected a rate in Hz > 0",
                    i + 1
                )
            })?;
        if name.is_empty() {
            return Err(format!(
                "--rates: item {} (`{item}`): empty sensor name",
                i + 1
            ));
        }
        if sensors.iter().any(|s: &Sensor| s.name == name) {
            return Err(format!("--rates: sensor `{name}` given twice"));
        }
        sensors.push(Sensor {
            name,
            rate_hz: rate,
        });
    }
    Ok(sensors)
}

/// A links matrix: header `sensor,<actuator>,<actuator>,…`, one row per sensor with the rate
/// (Hz) that actuator needs from it, empty or 0 where the sensor does not feed it (K_B = 0).
pub fn read_links<R: Read>(source: &str, input: R) -> Result<Vec<Sensor>, InputError> {
    let mut table = CsvTable::new(source, input)?;
    let name = table.column("sensor")?;
    let mut sensors: Vec<Sensor> = Vec::new();
    while let Some(row) = table.next_row()? {
        let sensor = row.text(name).to_string();
        if sensor.is_empty() {
            return Err(row.error(name, "empty sensor name"));
        }
        if sensors.iter().any(|s| s.name == sensor) {
            return Err(row.error(name, format!("sensor `{sensor}` listed twice")));
        }
        let mut rate: f64 = 0.0;
        for column in (0..row.width()).filter(|c| *c != name) {
            if let Some(f) = row.optional_number(column)? {
                if f < 0.0 {
                    return Err(row.error(column, format!("a link rate cannot be negative ({f})")));
                }
                rate = rate.max(f);
            }
        }
        if rate <= 0.0 {
            return Err(row.error(
                name,
                format!("sensor `{sensor}` feeds no actuator (every link empty or 0)"),
            ));
        }
        sensors.push(Sensor {
            name: sensor,
            rate_hz: rate,
        });
    }
    if sensors.is_empty() {
        return Err(InputError::whole(source, "no sensor rows"));
    }
    Ok(sensors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_lists() {
        let s = parse_rates("15, 25,27").unwrap();
        assert_eq!(
            s[1],
            Sensor {
                name: "s2".into(),
                rate_hz: 25.0
            }
        );
        let s = parse_rates("accel=100,gyro=200").unwrap();
        assert_eq!(s[0].name, "accel");
        assert!(parse_rates("15,x").unwrap_err().contains("item 2 (`x`)"));
        assert!(parse_rates("15,-3").is_err());
        assert!(parse_rates("a=1,a=2").unwrap_err().contains("twice"));
    }

    #[test]
    fn links_take_the_largest_per_sensor() {
        // The structure (4.48): actuator 1 ← sensors 1, 2, 3; actuator 2 ← 3, n; m ← 2, 3, n.
        let text = "sensor,act1,act2,actm\n1,15,,\n2,20,,25\n3,10,31,12\nn,,40,35\n";
        let sensors = read_links("links.csv", text.as_bytes()).unwrap();
        let rates: Vec<f64> = sensors.iter().map(|s| s.rate_hz).collect();
        assert_eq!(rates, [15.0, 25.0, 31.0, 40.0]);
        let bad = "sensor,a1\nx,fast\n";
        let error = read_links("links.csv", bad.as_bytes()).unwrap_err();
        assert_eq!(
            error.to_string(),
            "links.csv:2: field `a1`: expected a finite number, got `fast`"
        );
        let idle = "sensor,a1\nx,0\n";
        assert!(read_links("l.csv", idle.as_bytes())
            .unwrap_err()
            .message
            .contains("feeds no actuator"));
    }
}

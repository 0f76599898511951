//! The `[process.calibration.*]` blocks of the configuration, printed so that they paste in as
//! they are. Coefficients are K of the model U = K·x + U0 in LSB per SI unit.

use std::fmt::Write;

use nalgebra::{Matrix3, Vector3};

/// One sensor's block.
#[derive(Debug, Clone)]
pub struct CalibrationBlock<'a> {
    /// `accel`, `gyro` or `mag`.
    pub sensor: &'a str,
    /// The comment after the table header (the model and how it is applied).
    pub model: &'a str,
    /// Comment lines printed above the keys (fit quality, what the input did not determine).
    pub notes: Vec<String>,
    pub lsb_per_unit: f64,
    pub unit: &'a str,
    pub k: Matrix3<f64>,
    pub u0: Vector3<f64>,
    /// g-sensitivity (gyro only), LSB per m/s².
    pub b: Option<Matrix3<f64>>,
}

impl CalibrationBlock<'_> {
    pub fn render(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "[process.calibration.{}]   # {}",
            self.sensor, self.model
        );
        for note in &self.notes {
            let _ = writeln!(out, "# {note}");
        }
        let _ = writeln!(
            out,
            "lsb_per_unit = {}   # nominal scale the driver used (LSB per {})",
            number(self.lsb_per_unit),
            self.unit
        );
        let _ = writeln!(out, "k = {}   # LSB per {}", matrix(&self.k), self.unit);
        let _ = writeln!(out, "u0 = {}   # LSB", vector(self.u0.iter()));
        if let Some(b) = &self.b {
            let _ = writeln!(out, "b = {}   # g-sensitivity, LSB per m/s²", matrix(b));
        }
        out
    }
}

/// A float as TOML: Rust's shortest round-trip form, always with a point or an exponent.
fn number(value: f64) -> String {
    let text = format!("{value:?}");
    if text.contains(['.', 'e', 'E']) || text.contains("inf") || text.contains("NaN") {
        text
    } else {
        format!("{text}.0")
    }
}

fn vector<'a>(values: impl Iterator<Item = &'a f64>) -> String {
    let cells: Vec<String> = values.map(|v| number(*v)).collect();
    format!("[{}]", cells.join(", "))
}

fn matrix(m: &Matrix3<f64>) -> String {
    let rows: Vec<String> = m.row_iter().map(|r| vector(r.iter())).collect();
    format!("[{}]", rows.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_toml_floats() {
        assert_eq!(number(1.0), "1.0");
        assert_eq!(number(-3.25), "-3.25");
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(1670.0), "1670.0");
    }

    #[test]
    fn block_layout() {
        let block = CalibrationBlock {
            sensor: "gyro",
            model: "U = K·ω + U0 + B·a",
            notes: vec!["note".into()],
            lsb_per_unit: 2.0,
            unit: "rad/s",
            k: Matrix3::identity(),
            u0: Vector3::new(1.0, 2.0, 3.5),
            b: Some(Matrix3::zeros()),
        };
        let text = block.render();
        assert!(text.starts_with("[process.calibration.gyro]   # U = K·ω + U0 + B·a\n# note\n"));
        assert!(text.contains("k = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"));
        assert!(text.contains("u0 = [1.0, 2.0, 3.5]"));
        assert!(text.contains("b = [[0.0, 0.0, 0.0]"));
    }
}

//! Accelerometer calibration from eight positions on a dividing head (eq. 6.4, Table 6.3).

use std::io::Read;

use nalgebra::{Matrix3, Vector3};

use super::{AffineModel, Means};
use crate::input::{CsvTable, InputError};

/// The local gravity of the dissertation's measurements (m/s²), used by eq. 6.4.
pub const SEED_GRAVITY: f64 = 9.8106;

/// Specific force direction (in units of g) of each position 1–8 of Table 6.3 / С.1: about X
/// 0°, 90°, 180°, 270°, then about Y 0°, 90°, 180°, 270°.
pub const POSITION_GRAVITY: [[f64; 3]; 8] = [
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, -1.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0],
    [0.0, 0.0, -1.0],
    [-1.0, 0.0, 0.0],
];

/// The fitted model and how well it explains its own positions.
#[derive(Debug, Clone)]
pub struct AccelFit {
    pub model: AffineModel,
    /// K⁻¹, the matrix applied to U − U0 (the text's "Q").
    pub k_inv: Matrix3<f64>,
    /// Largest |K⁻¹(U_i − U0) − g·e_i| over the eight positions (m/s²).
    pub max_residual: f64,
}

/// Mean outputs of positions 1–8, averaged from `position,ux,uy,uz` rows.
pub fn read_positions<R: Read>(source: &str, input: R) -> Result<[Vector3<f64>; 8], InputError> {
    let mut table = CsvTable::new(source, input)?;
    let columns = [
        table.column("position")?,
        table.column("ux")?,
        table.column("uy")?,
        table.column("uz")?,
    ];
    let mut means = Means::<usize, 3>::default();
    while let Some(row) = table.next_row()? {
        let position = row.text(columns[0]);
        let index = match position.parse::<usize>() {
            Ok(p @ 1..=8) => p,
            _ => {
                return Err(row.error(
                    columns[0],
                    format!("expected a position 1–8 (Table 6.3 order), got `{position}`"),
                ))
            }
        };
        let u = [
            row.number(columns[1])?,
            row.number(columns[2])?,
            row.number(columns[3])?,
        ];
        means.add(index, u);
    }
    let missing: Vec<String> = (1..=8)
        .filter(|p| means.mean(p).is_none())
        .map(|p| p.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(InputError::field(
            source,
            "position",
            format!(
                "too few positions: need all 8 of Table 6.3, missing {}",
                missing.join(", ")
            ),
        ));
    }
    Ok(std::array::from_fn(|i| {
        Vector3::from(means.mean(&(i + 1)).unwrap_or_default())
    }))
}

/// Eq. 6.4: for each output channel c, k_cx = (U6 − U8)/2g, k_cy = (U4 − U2)/2g,
/// k_cz = (U1 − U3 + U5 − U7)/4g, U_c0 = mean of all eight.
pub fn fit(u: &[Vector3<f64>; 8], g: f64) -> Result<AccelFit, String> {
    let column_x = (u[5] - u[7]) / (2.0 * g);
    let column_y = (u[3] - u[1]) / (2.0 * g);
    let column_z = (u[0] - u[2] + u[4] - u[6]) / (4.0 * g);
    let u0 = u.iter().sum::<Vector3<f64>>() / 8.0;
    let model = AffineModel {
        k: Matrix3::from_columns(&[column_x, column_y, column_z]),
        u0,
    };
    let k_inv = model.inverse("accel")?;
    let max_residual = u
        .iter()
        .zip(POSITION_GRAVITY)
        .map(|(ui, e)| (k_inv * (ui - u0) - Vector3::from(e) * g).norm())
        .fold(0.0, f64::max);
    Ok(AccelFit {
        model,
        k_inv,
        max_residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 6.3 of the dissertation.
    pub(crate) fn table_6_3() -> [Vector3<f64>; 8] {
        [
            Vector3::new(803.418994, 311.407164, 17529.0496),
            Vector3::new(26.7095477, -16187.076, 1032.38258),
            Vector3::new(-800.87609, 115.138391, -15858.316),
            Vector3::new(-41.495309, 16684.2511, 596.768036),
            Vector3::new(810.269578, 328.632409, 17533.8263),
            Vector3::new(16338.1112, 284.113521, 39.3573642),
            Vector3::new(-772.21786, 48.4185509, -15854.367),
            Vector3::new(-16316.237, 114.173331, 1601.09744),
        ]
    }

    #[test]
    fn table_6_4_full_precision() {
        let fit = fit(&table_6_3(), SEED_GRAVITY).unwrap();
        let expected_k = Matrix3::new(
            1664.23808, -3.47608, 81.20764, 8.66105, 1675.29647, 12.14204, -79.59452, -22.20122,
            1701.61761,
        );
        let expected_u0 = Vector3::new(5.96038, 212.38231, 827.47479);
        for (got, want) in fit.model.k.iter().zip(expected_k.iter()) {
            assert!((got - want).abs() < 6e-6, "k {got} vs {want}");
        }
        for (got, want) in fit.model.u0.iter().zip(expected_u0.iter()) {
            assert!((got - want).abs() < 6e-6, "u0 {got} vs {want}");
        }
        // The model explains its own positions to a few mm/s²: the cross-axis terms are real.
        assert!(fit.max_residual < 0.05, "{}", fit.max_residual);
    }

    #[test]
    fn printed_inverse_of_the_rounded_matrix() {
        // The text inverts its rounded A (L5715–5730); the printed "Q" matches to 1e-12.
        let model = AffineModel {
            k: Matrix3::new(
                1664.238, -3.476, 81.2076, 8.6610, 1675.29647, 12.142, -79.594524, -22.2,
                1701.61761,
            ),
            u0: Vector3::zeros(),
        };
        let q = model.inverse("accel").unwrap();
        let printed = Matrix3::new(
            0.000599502462790131,
            8.64670928971148e-07,
            -2.86166849388068e-05,
            -3.30225503214082e-06,
            0.000596848075246472,
            -4.10125111710297e-06,
            2.79991243748909e-05,
            7.82717001940275e-06,
            0.000586284024651718,
        );
        for (got, want) in q.iter().zip(printed.iter()) {
            assert!(((got - want) / want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn table_6_5_pitch() {
        // a = K⁻¹(U − U0) for the 30° row gives a_y = 4.835, pitch asin(a_y/g) = 29.529°
        // (the table's 29.59 is a misprint).
        let fit = fit(&table_6_3(), SEED_GRAVITY).unwrap();
        let u0 = Vector3::new(5.96, 212.3823, 827.47479);
        let a = fit.k_inv * (Vector3::new(407.669, 8414.885, 15219.394) - u0);
        assert!(
            (a.x + 0.1639).abs() < 5e-4 && (a.y - 4.835).abs() < 5e-4,
            "{a}"
        );
        assert!((a.z - 8.513).abs() < 5e-4, "{a}");
        let pitch = (a.y / SEED_GRAVITY).asin().to_degrees();
        assert!((pitch - 29.529).abs() < 1e-3, "{pitch}");
    }

    #[test]
    fn raw_rows_are_averaged_and_gaps_reported() {
        let data = "position,ux,uy,uz\n1,1,2,3\n1,3,4,5\n2,0,0,0\n";
        let error = read_positions("raw.csv", data.as_bytes()).unwrap_err();
        assert!(
            error.to_string().contains("missing 3, 4, 5, 6, 7, 8"),
            "{error}"
        );
        let mut text = String::from("position,ux,uy,uz\n");
        for p in 1..=8 {
            text.push_str(&format!("{p},{p},0,0\n{p},{},0,0\n", p + 2));
        }
        let means = read_positions("raw.csv", text.as_bytes()).unwrap();
        assert_eq!(means[0].x, 2.0);
        assert_eq!(means[7].x, 9.0);
        let bad = "position,ux,uy,uz\n9,1,2,3\n";
        let error = read_positions("bad.csv", bad.as_bytes()).unwrap_err();
        assert_eq!(error.line, Some(2));
        assert_eq!(error.field.as_deref(), Some("position"));
    }
}

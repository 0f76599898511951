//! Magnetometer calibration on a turntable in two mountings (§6.3.6, eqs. 6.9–6.15, Fig. 6.20).
//!
//! Mounting a: X north at 0°, Z up, T = (B_h cos α, B_h sin α, B_v) (6.9).
//! Mounting b: X north at 0°, Y down, T = (B_h cos α, −B_v, B_h sin α) (6.12).

use std::io::Read;

use nalgebra::{Matrix3, Vector3};

use super::{AffineModel, Means};
use crate::input::{CsvTable, InputError};

/// Horizontal and vertical field of the dissertation's site (nT, L6007).
pub const SEED_FIELD_NT: (f64, f64) = (18964.0, -46962.0);

/// A mounting of Fig. 6.20.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Mounting {
    A,
    B,
}

/// Mean outputs per mounting and turntable angle.
#[derive(Debug, Clone, Default)]
pub struct MagData {
    /// (mounting, angle in millidegrees) → mean (U_X, U_Y, U_Z).
    means: Means<(Mounting, i64), 3>,
}

/// The fitted model and its check against the known field at every recorded angle.
#[derive(Debug, Clone)]
pub struct MagFit {
    /// K in LSB per nT, U0 in LSB.
    pub model: AffineModel,
    pub k_inv: Matrix3<f64>,
    /// Largest |K⁻¹(U − U0) − T(α)| over the angles of orientation a, then b (nT).
    pub max_residual_nt: [f64; 2],
}

impl MagData {
    pub fn add(&mut self, mounting: Mounting, angle_deg: f64, u: [f64; 3]) {
        self.means.add((mounting, millidegrees(angle_deg)), u);
    }

    fn at(&self, mounting: Mounting, angle_deg: f64) -> Option<Vector3<f64>> {
        self.means
            .mean(&(mounting, millidegrees(angle_deg)))
            .map(Vector3::from)
    }
}

fn millidegrees(angle_deg: f64) -> i64 {
    (angle_deg * 1000.0).round() as i64
}

/// The field the sensor sees in a mounting at a table angle (nT).
pub fn expected_field(mounting: Mounting, angle_deg: f64, b_h: f64, b_v: f64) -> Vector3<f64> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    match mounting {
        Mounting::A => Vector3::new(b_h * c, b_h * s, b_v),
        Mounting::B => Vector3::new(b_h * c, -b_v, b_h * s),
    }
}

/// Reads `orientation,angle_deg,ux,uy,uz` rows (orientation `a` or `b`; raw rows averaged).
pub fn read<R: Read>(source: &str, input: R) -> Result<MagData, InputError> {
    let mut table = CsvTable::new(source, input)?;
    let orientation = table.column("orientation")?;
    let angle = table.column("angle_deg")?;
    let u = [
        table.column("ux")?,
        table.column("uy")?,
        table.column("uz")?,
    ];
    let mut data = MagData::default();
    while let Some(row) = table.next_row()? {
        let mounting = match row.text(orientation) {
            t if t.eq_ignore_ascii_case("a") => Mounting::A,
            t if t.eq_ignore_ascii_case("b") => Mounting::B,
            t => return Err(row.error(orientation, format!("expected `a` or `b`, got `{t}`"))),
        };
        let angle_deg = row.number(angle)?;
        data.add(
            mounting,
            angle_deg,
            [row.number(u[0])?, row.number(u[1])?, row.number(u[2])?],
        );
    }
    Ok(data)
}

/// Eqs. 6.10–6.14, per output row: k_x = (U0° − U180°)/2B_h and k_y = (U90° − U270°)/2B_h in
/// mounting a; U0 = (U′0° + U′180°)/2 + k_y·B_v in mounting b; k_z = (U0° + U180° − 2U0)/2B_v in a.
pub fn fit(data: &MagData, b_h: f64, b_v: f64, source: &str) -> Result<MagFit, InputError> {
    let need = |mounting: Mounting, angle: f64| {
        data.at(mounting, angle).ok_or_else(|| {
            let name = if mounting == Mounting::A { "a" } else { "b" };
            InputError::field(
                source,
                "angle_deg",
                format!("too few positions: orientation {name} needs angle {angle}° (6.10–6.14 use a: 0, 90, 180, 270 and b: 0, 180)"),
            )
        })
    };
    let a0 = need(Mounting::A, 0.0)?;
    let a90 = need(Mounting::A, 90.0)?;
    let a180 = need(Mounting::A, 180.0)?;
    let a270 = need(Mounting::A, 270.0)?;
    let b0 = need(Mounting::B, 0.0)?;
    let b180 = need(Mounting::B, 180.0)?;
    let k_x = (a0 - a180) / (2.0 * b_h);
    let k_y = (a90 - a270) / (2.0 * b_h);
    let u0 = (b0 + b180) / 2.0 + k_y * b_v;
    let k_z = (a0 + a180 - 2.0 * u0) / (2.0 * b_v);
    let model = AffineModel {
        k: Matrix3::from_columns(&[k_x, k_y, k_z]),
        u0,
    };
    let k_inv = model
        .inverse("mag")
        .map_err(|message| InputError::whole(source, message))?;
    let mut max_residual_nt = [0.0f64; 2];
    for ((mounting, milli), u) in data.means.iter() {
        let t = k_inv * (Vector3::from(u) - u0);
        let error = (t - expected_field(*mounting, *milli as f64 / 1000.0, b_h, b_v)).norm();
        let slot = &mut max_residual_nt[*mounting as usize];
        *slot = slot.max(error);
    }
    Ok(MagFit {
        model,
        k_inv,
        max_residual_nt,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 6.9: α, then U_X, U_Y, U_Z of mounting a, then of mounting b.
    pub(crate) const TABLE_6_9: [(f64, [f64; 3], [f64; 3]); 13] = [
        (
            0.0,
            [240.3558, -258.4923, -282.8714],
            [232.6558, 256.7519, 114.7131],
        ),
        (
            30.0,
            [209.1716, -135.2888, -284.4551],
            [199.1959, 266.9017, 219.0599],
        ),
        (
            60.0,
            [125.5631, -44.8091, -285.0419],
            [113.8107, 275.2361, 295.5739],
        ),
        (
            90.0,
            [11.7449, -11.2143, -283.6456],
            [-0.6559, 279.9059, 325.0541],
        ),
        (
            120.0,
            [-101.7102, -43.7399, -280.5519],
            [-113.4541, 277.8303, 298.9297],
        ),
        (
            150.0,
            [-183.9562, -132.7759, -277.0101],
            [-194.1136, 271.8628, 225.2665],
        ),
        (
            180.0,
            [-213.7425, -254.4305, -272.8729],
            [-222.0211, 262.3875, 122.2481],
        ),
        (
            210.0,
            [-182.9617, -376.6771, -270.6257],
            [-189.2329, 251.5309, 17.9088],
        ),
        (
            240.0,
            [-100.0683, -466.2854, -269.3543],
            [-104.4479, 243.4397, -60.2063],
        ),
        (
            270.0,
            [13.9952, -499.7591, -270.5577],
            [10.4205, 238.7882, -90.3142],
        ),
        (
            300.0,
            [127.5779, -468.2123, -273.7365],
            [123.8926, 240.2207, -64.6301],
        ),
        (
            330.0,
            [210.3789, -379.3324, -277.4887],
            [205.7122, 246.4799, 10.9891],
        ),
        (
            360.0,
            [240.1131, -257.2397, -281.6103],
            [233.0065, 256.5758, 114.9137],
        ),
    ];

    fn table() -> MagData {
        let mut data = MagData::default();
        for (angle, a, b) in TABLE_6_9 {
            data.add(Mounting::A, angle, a);
            data.add(Mounting::B, angle, b);
        }
        data
    }

    #[test]
    fn table_6_10_full_precision() {
        let (b_h, b_v) = SEED_FIELD_NT;
        let fit = fit(&table(), b_h, b_v, "t").unwrap();
        let k = fit.model.k;
        // Full-precision values of the digest, relative 1e-5; the others as printed (5 digits).
        let full = [
            ((0, 0), 0.0119726),
            ((1, 1), 0.0128809),
            ((1, 2), -0.00189259),
            ((2, 2), 0.00878491),
        ];
        for ((r, c), want) in full {
            assert!(
                ((k[(r, c)] - want) / want).abs() < 1e-5,
                "k{r}{c} = {}",
                k[(r, c)]
            );
        }
        let printed = [
            ((0, 1), -5.9333e-5),
            ((0, 2), -1.1079e-4),
            ((1, 0), -1.0709e-4),
            ((2, 0), -2.6362e-4),
            ((2, 1), -3.4507e-4),
        ];
        for ((r, c), want) in printed {
            assert!(
                ((k[(r, c)] - want) / want).abs() < 1e-4,
                "k{r}{c} = {}",
                k[(r, c)]
            );
        }
        let u0 = [8.103645, -345.34068, 134.685883];
        for (got, want) in fit.model.u0.iter().zip(u0) {
            assert!((got - want).abs() < 5e-6, "u0 {got} vs {want}");
        }
        // The identity of T12: position a at 0° gives the field exactly.
        let t = fit.k_inv * (Vector3::from(TABLE_6_9[0].1) - fit.model.u0);
        assert!((t - Vector3::new(b_h, 0.0, b_v)).norm() < 1e-6, "{t}");
        // Orientation a holds at every angle to 0.4 % of the field; orientation b, of which only
        // 0° and 180° enter the fit, is off by 7200 nT (14 %) at 270° in the seed's data.
        let [a, b] = fit.max_residual_nt;
        assert!(a < 200.0 && (7000.0..7300.0).contains(&b), "{a} {b}");
    }

    #[test]
    fn missing_angle_and_bad_orientation() {
        let mut data = table();
        data.means = Means::default();
        data.add(Mounting::A, 0.0, [1.0, 2.0, 3.0]);
        let error = fit(&data, 1.0, 1.0, "m.csv").unwrap_err();
        assert!(
            error.message.contains("orientation a needs angle 90"),
            "{error}"
        );
        let text = "orientation,angle_deg,ux,uy,uz\nc,0,1,2,3\n";
        let error = read("m.csv", text.as_bytes()).unwrap_err();
        assert_eq!(
            error.to_string(),
            "m.csv:2: field `orientation`: expected `a` or `b`, got `c`"
        );
    }
}

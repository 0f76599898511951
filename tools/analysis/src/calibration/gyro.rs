//! Gyro calibration in two stages (§6.3.4, digest §5.2): a rate table gives the scale factors,
//! static positions on the dividing head give the zero offsets and the g-sensitivity (eq. 6.7).
//!
//! Input rows are `stage,axis,rate_dps,position,u`: `axis` is the output channel. An optional
//! `about` column names the table's rotation axis when it differs from the channel (cross-axis
//! data); without it each rate row is a same-axis point, as in Table Т.1.

use std::io::Read;

use nalgebra::{Matrix3, Vector3};

use super::accel::POSITION_GRAVITY;
use super::{axis_index, Means, AXES};
use crate::input::{CsvTable, InputError};

/// Averaged points of both stages.
#[derive(Debug, Clone, Default)]
pub struct GyroData {
    /// (channel, rotation axis, rate bits) → (rate °/s, mean U).
    rate: Means<(usize, usize, u64), 2>,
    /// (channel, position 1–8) → mean U.
    statics: Means<(usize, usize), 1>,
}

impl GyroData {
    pub fn add_rate(&mut self, channel: usize, about: usize, rate_dps: f64, u: f64) {
        self.rate
            .add((channel, about, rate_dps.to_bits()), [rate_dps, u]);
    }

    pub fn add_static(&mut self, channel: usize, position: usize, u: f64) {
        self.statics.add((channel, position), [u]);
    }
}

/// A straight-line fit U = k·ω + U0Σ over the rate points of one channel and rotation axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLine {
    /// LSB per °/s.
    pub k: f64,
    /// LSB (the intercept; it still holds the g-terms of the table's orientation).
    pub u0: f64,
    pub points: usize,
}

/// The stage-2 result of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticStage {
    pub u0: f64,
    /// g-sensitivity along body x, y, z (LSB per m/s²); None where no opposite pair was recorded.
    pub b: [Option<f64>; 3],
}

/// The model U = K·ω + U0 + B·a.
#[derive(Debug, Clone)]
pub struct GyroFit {
    /// LSB per °/s (row = output channel, column = rotation axis).
    pub k_dps: Matrix3<f64>,
    pub u0: Vector3<f64>,
    /// LSB per m/s².
    pub b: Matrix3<f64>,
    /// What the inputs did not determine (said in the TOML comments).
    pub notes: Vec<String>,
}

/// Least squares of stage 1 (L5801) with every point paired to its own rate:
/// k = (ΣωΣU − NΣωU)/((Σω)² − NΣω²), U0Σ = (ΣU − kΣω)/N.
pub fn rate_line(points: &[(f64, f64)]) -> Option<RateLine> {
    let n = points.len() as f64;
    let (sw, su, sww, swu) = points.iter().fold((0.0, 0.0, 0.0, 0.0), |acc, (w, u)| {
        (acc.0 + w, acc.1 + u, acc.2 + w * w, acc.3 + w * u)
    });
    let denominator = sw * sw - n * sww;
    if points.len() < 2 || denominator.abs() <= 1e-12 * n * sww {
        return None;
    }
    let k = (sw * su - n * swu) / denominator;
    Some(RateLine {
        k,
        u0: (su - k * sw) / n,
        points: points.len(),
    })
}

/// Stage 2 (L5830): for each pair of opposite positions, b = (U₊ − U₋)/2g along that axis;
/// U0 = the mean of all positions (gravity cancels over opposite pairs).
pub fn static_stage(positions: &[(usize, f64)], g: f64) -> Result<StaticStage, String> {
    let mean_of = |p: usize| positions.iter().find(|(q, _)| *q == p).map(|(_, u)| *u);
    let mut sums = [(0.0, 0); 3];
    for &(p, u_p) in positions {
        let q = pair_of(p);
        let Some(u_q) = mean_of(q) else {
            return Err(format!(
                "static position {p} has no opposite position {q} recorded (pairs: 1–3, 5–7, 2–4, 6–8)"
            ));
        };
        // Each pair is counted once, from its position with gravity along +axis.
        if let Some(axis) = POSITION_GRAVITY[p - 1].iter().position(|v| *v > 0.0) {
            sums[axis].0 += (u_p - u_q) / (2.0 * g);
            sums[axis].1 += 1;
        }
    }
    let u0 = positions.iter().map(|(_, u)| u).sum::<f64>() / positions.len() as f64;
    Ok(StaticStage {
        u0,
        b: sums.map(|(sum, count)| (count > 0).then(|| sum / count as f64)),
    })
}

/// The position of the dividing head opposite to `p` (gravity reversed, same rotation).
fn pair_of(p: usize) -> usize {
    match p {
        1 => 3,
        3 => 1,
        5 => 7,
        7 => 5,
        2 => 4,
        4 => 2,
        6 => 8,
        _ => 6,
    }
}

/// Reads both stages from `stage,axis,rate_dps,position,u` rows (raw rows are averaged).
pub fn read<R: Read>(source: &str, input: R) -> Result<GyroData, InputError> {
    let mut table = CsvTable::new(source, input)?;
    let stage = table.column("stage")?;
    let axis = table.column("axis")?;
    let rate = table.column("rate_dps")?;
    let position = table.column("position")?;
    let u = table.column("u")?;
    let about = table.optional_column("about");
    let mut data = GyroData::default();
    while let Some(row) = table.next_row()? {
        let channel = axis_index(row.text(axis)).ok_or_else(|| {
            row.error(
                axis,
                format!("expected x, y or z, got `{}`", row.text(axis)),
            )
        })?;
        let value = row.number(u)?;
        match row.text(stage) {
            s if s.eq_ignore_ascii_case("rate") => {
                let rotation = match about {
                    Some(c) if !row.text(c).is_empty() => {
                        axis_index(row.text(c)).ok_or_else(|| {
                            row.error(c, format!("expected x, y or z, got `{}`", row.text(c)))
                        })?
                    }
                    _ => channel,
                };
                data.add_rate(channel, rotation, row.number(rate)?, value);
            }
            s if s.eq_ignore_ascii_case("static") => {
                let text = row.text(position);
                match text.parse::<usize>() {
                    Ok(p @ 1..=8) => data.add_static(channel, p, value),
                    _ => {
                        return Err(row.error(
                            position,
                            format!("expected a dividing-head position 1–8, got `{text}`"),
                        ))
                    }
                }
            }
            other => {
                return Err(row.error(stage, format!("expected `rate` or `static`, got `{other}`")))
            }
        }
    }
    Ok(data)
}

/// Both stages for all three channels.
pub fn fit(data: &GyroData, g: f64, source: &str) -> Result<GyroFit, InputError> {
    let mut k_dps = Matrix3::zeros();
    let mut u0 = Vector3::zeros();
    let mut b = Matrix3::zeros();
    let mut notes = Vec::new();
    for channel in 0..3 {
        for about in 0..3 {
            let points: Vec<(f64, f64)> = data
                .rate
                .iter()
                .filter(|((c, r, _), _)| *c == channel && *r == about)
                .map(|(_, [w, u])| (w, u))
                .collect();
            let line = rate_line(&points);
            match (line, channel == about) {
                (Some(line), true) => {
                    k_dps[(channel, about)] = line.k;
                    u0[channel] = line.u0;
                }
                (Some(line), false) => k_dps[(channel, about)] = line.k,
                (None, true) => {
                    return Err(InputError::field(
                        source,
                        "rate_dps",
                        format!(
                            "too few rate-table points for axis {}: need at least 2 different rates, got {}",
                            AXES[channel],
                            points.len()
                        ),
                    ))
                }
                (None, false) if !points.is_empty() => {
                    return Err(InputError::field(
                        source,
                        "rate_dps",
                        format!(
                            "channel {} about {}: need at least 2 different rates for a cross-axis term",
                            AXES[channel], AXES[about]
                        ),
                    ))
                }
                (None, false) => {}
            }
        }
        let has_cross = (0..3).any(|r| r != channel && k_dps[(channel, r)] != 0.0);
        if !has_cross {
            notes.push(format!(
                "axis {}: no rate-table data about the other axes, so its cross-axis k terms are 0",
                AXES[channel]
            ));
        }
        let positions: Vec<(usize, f64)> = data
            .statics
            .iter()
            .filter(|((c, _), _)| *c == channel)
            .map(|((_, p), [u])| (*p, u))
            .collect();
        if positions.is_empty() {
            notes.push(format!(
                "axis {}: no static stage, so u0 is the rate-table intercept and its g-sensitivity is 0",
                AXES[channel]
            ));
            continue;
        }
        let stage = static_stage(&positions, g).map_err(|message| {
            InputError::field(
                source,
                "position",
                format!("axis {}: {message}", AXES[channel]),
            )
        })?;
        u0[channel] = stage.u0;
        for (axis, value) in stage.b.iter().enumerate() {
            match value {
                Some(v) => b[(channel, axis)] = *v,
                None => notes.push(format!(
                    "axis {}: no static pair along {}, so b_{}{} is 0",
                    AXES[channel], AXES[axis], AXES[channel], AXES[axis]
                )),
            }
        }
    }
    Ok(GyroFit {
        k_dps,
        u0,
        b,
        notes,
    })
}

impl GyroFit {
    /// The same-axis rate of channel c (°/s) with the cross-axis rates neglected:
    /// ω = (U − U0 − b·a)/k (L5855).
    pub fn rate_dps(&self, channel: usize, u: f64, a: Vector3<f64>) -> f64 {
        (u - self.u0[channel] - (self.b.row(channel) * a)[0]) / self.k_dps[(channel, channel)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::accel::SEED_GRAVITY;

    const RATES: [f64; 15] = [
        -150.0, -120.0, -100.0, -80.0, -60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0, 80.0, 100.0,
        120.0, 150.0,
    ];
    /// Table Т.1, columns X, Y, Z.
    const T1: [[f64; 3]; 15] = [
        [19545.3458, 19765.6504, 19425.1257],
        [15560.222, 15810.9638, 15482.1082],
        [13004.185, 13299.9495, 12952.4003],
        [10315.6329, 10655.8893, 10324.5121],
        [7683.85481, 8041.92396, 7726.75393],
        [5003.21733, 5407.43199, 5089.35593],
        [2339.73414, 2794.4515, 2474.1904],
        [-261.56183, 225.788465, -117.08556],
        [-2897.6934, -2360.5479, -2704.2173],
        [-5548.0691, -4979.3358, -5321.4228],
        [-8220.7701, -7606.5181, -7967.0675],
        [-10853.159, -10199.424, -10558.973],
        [-13563.432, -12851.641, -13202.44],
        [-16117.749, -15373.605, -15752.24],
        [-20099.488, -19326.375, -19681.963],
    ];
    const Z_STATIC: [f64; 4] = [-116.14361, -116.90385, -117.27909, -116.40764];

    fn column(c: usize) -> Vec<(f64, f64)> {
        RATES.iter().zip(T1).map(|(w, row)| (*w, row[c])).collect()
    }

    #[test]
    fn corrected_rate_regression() {
        // N = 15 with each output paired to its own rate (the digest's correction of Table 6.6).
        let expected = [
            (-132.253176, -273.98203),
            (-130.280250, 220.306808),
            (-130.407271, -122.064173),
        ];
        for (c, (k, u0)) in expected.into_iter().enumerate() {
            let line = rate_line(&column(c)).unwrap();
            assert_eq!(line.points, 15);
            assert!((line.k - k).abs() < 5e-6, "axis {c}: k {}", line.k);
            assert!((line.u0 - u0).abs() < 5e-6, "axis {c}: u0 {}", line.u0);
        }
    }

    #[test]
    fn one_rate_is_not_a_line() {
        assert!(rate_line(&[(10.0, 1.0), (10.0, 2.0)]).is_none());
        assert!(rate_line(&[(10.0, 1.0)]).is_none());
    }

    #[test]
    fn static_stage_z_gives_table_6_7() {
        let positions: Vec<(usize, f64)> = (1..=4).zip(Z_STATIC).collect();
        let stage = static_stage(&positions, SEED_GRAVITY).unwrap();
        assert!(
            (stage.b[1].unwrap() - 0.0252895).abs() < 5e-8,
            "{:?}",
            stage.b
        );
        assert!(
            (stage.b[2].unwrap() - 0.0578701).abs() < 5e-8,
            "{:?}",
            stage.b
        );
        assert_eq!(stage.b[0], None);
        assert!((stage.u0 + 116.683548).abs() < 5e-7, "{}", stage.u0);
        let lonely = static_stage(&[(1, 0.0), (2, 1.0), (4, 2.0)], SEED_GRAVITY);
        assert!(lonely.unwrap_err().contains("position 1 has no opposite"));
    }

    #[test]
    fn table_6_8_z_column() {
        let mut data = GyroData::default();
        for c in 0..3 {
            for (w, u) in column(c) {
                data.add_rate(c, c, w, u);
            }
        }
        for (p, u) in (1..=4).zip(Z_STATIC) {
            data.add_static(2, p, u);
        }
        let fit = fit(&data, SEED_GRAVITY, "t1").unwrap();
        let measured = [
            -149.8478, -119.6116, -100.2131, -80.0617, -60.1414, -39.9171, -19.8632, 0.007436,
            19.8463, 39.9158, 60.2033, 80.0788, 100.3497, 119.9022, 150.0365,
        ];
        let a = Vector3::new(0.0, 0.0, SEED_GRAVITY);
        for (row, want) in T1.iter().zip(measured) {
            let got = fit.rate_dps(2, row[2], a);
            // Printed to 4 decimals; −39.9171 is the one that computes to −39.91704.
            assert!((got - want).abs() < 7e-5, "{got} vs {want}");
        }
        assert!(fit
            .notes
            .iter()
            .any(|n| n.contains("axis x: no static stage")));
        assert_eq!(fit.k_dps[(2, 0)], 0.0);
    }

    #[test]
    fn bad_rows_name_their_field() {
        let data = "stage,axis,rate_dps,position,u\nrate,w,10,,1\n";
        let error = read("g.csv", data.as_bytes()).unwrap_err();
        assert_eq!(
            error.to_string(),
            "g.csv:2: field `axis`: expected x, y or z, got `w`"
        );
        let data = "stage,axis,rate_dps,position,u\nspin,x,10,,1\n";
        let error = read("g.csv", data.as_bytes()).unwrap_err();
        assert_eq!(error.field.as_deref(), Some("stage"));
        let data = "stage,axis,rate_dps,position,u\nrate,x,10,,1\nrate,x,20,,2\n";
        let error = fit(&read("g.csv", data.as_bytes()).unwrap(), 9.81, "g.csv").unwrap_err();
        assert!(error.message.contains("axis y"), "{error}");
    }
}

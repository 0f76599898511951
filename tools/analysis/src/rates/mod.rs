//! The sampling-rate planner of §4.4 (digest rates-gnss.md §1): from the rates each sensor
//! needs, the polling cycle and program of least total interface rate.
//!
//! Steps (§1.8): f_i = max over the links of sensor i (4.49); f_Σ = Σ f_i (4.50); for each
//! candidate f_min, poll counts l_i = ⌈f_i/f_min⌉ (4.52), l_Σ = Σ l_i slots, f_Σ1 = f_min·l_Σ
//! (4.54); the exact placement gives K_D2 and f_Σ2 = K_D2·f_Σ1 (4.56), the slot rate at which every
//! sensor still gets its rate. The best variant has the least f_Σ2, then the fewest slots (L4258).
//!
//! Candidates: l_i is constant for f_min in [f_j/k, f_j/(k−1)) and f_Σ1 grows with f_min there, so
//! the optimum over all real f_min lies on some f_j/k (L4234 is k = 2). f_min ranges over
//! [min f_i, max f_i]: the slowest sensor is polled once a cycle, at f_min.

pub mod links;
pub mod placement;
pub mod program;

use serde::{Deserialize, Serialize};

pub use links::{parse_rates, read_links, Sensor};
pub use program::{PollingProgram, Slot};

/// One candidate cycle (a row of Tables 4.1 and 4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    pub f_min_hz: f64,
    /// l_i = ⌈f_i/f_min⌉, in the sensors' order.
    pub polls: Vec<u32>,
    /// f_Σ1 = f_min·l_Σ.
    pub f_sum1_hz: f64,
    /// K_D1 = f_Σ1/f_Σ.
    pub ratio1: f64,
    /// l_Σ, slots per cycle.
    pub l_sum: u32,
    /// K_D2 of the best placement.
    pub k_d2: f64,
    /// f_Σ2 = K_D2·f_Σ1: the slot rate of the program.
    pub f_sum2_hz: f64,
    /// The placement behind k_d2 (sensor index per slot); not part of the JSON shape.
    #[serde(skip)]
    pub slots: Vec<usize>,
    /// Whether the placement search proved k_d2 optimal.
    #[serde(skip)]
    pub exact: bool,
}

/// The planner's answer: `shmfusion plan-rates --json` prints exactly this.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatePlan {
    pub f_sum_hz: f64,
    pub variants: Vec<Variant>,
    pub best: Variant,
    pub program: Vec<Slot>,
}

/// Poll counts of a cycle at f_min. The tolerance keeps f_j/(f_j/k) at k under rounding.
pub fn polls(rates: &[f64], f_min: f64) -> Vec<u32> {
    rates
        .iter()
        .map(|f| ((f / f_min) * (1.0 - 1e-12)).ceil().max(1.0) as u32)
        .collect()
}

/// Variant at one f_min.
pub fn variant(rates: &[f64], f_min: f64) -> Variant {
    let f_sum: f64 = rates.iter().sum();
    let polls = polls(rates, f_min);
    let l_sum: u32 = polls.iter().sum();
    let f_sum1 = f_min * f64::from(l_sum);
    let placement = placement::place(&polls, placement::NODE_LIMIT);
    Variant {
        f_min_hz: f_min,
        polls,
        f_sum1_hz: f_sum1,
        ratio1: f_sum1 / f_sum,
        l_sum,
        k_d2: placement.k_d2,
        f_sum2_hz: placement.k_d2 * f_sum1,
        slots: placement.slots,
        exact: placement.exact,
    }
}

/// Every breakpoint f_j/k in [min f, max f], plus `extra` candidates in that range, ascending.
pub fn candidates(rates: &[f64], extra: &[f64]) -> Vec<f64> {
    let lo = rates.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = rates.iter().copied().fold(0.0, f64::max);
    let mut out: Vec<f64> = extra.to_vec();
    for &f in rates {
        let mut k = 1.0;
        while f / k >= lo * (1.0 - 1e-12) {
            out.push(f / k);
            k += 1.0;
        }
    }
    out.retain(|f| *f >= lo * (1.0 - 1e-12) && *f <= hi * (1.0 + 1e-12));
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    out
}

/// Plans the sensors' polling. `extra` adds candidate f_min values (e.g. the rows of Table 4.1).
pub fn plan(sensors: &[Sensor], extra: &[f64]) -> Result<RatePlan, String> {
    if sensors.is_empty() {
        return Err("no sensors to plan".into());
    }
    let rates: Vec<f64> = sensors.iter().map(|s| s.rate_hz).collect();
    let variants: Vec<Variant> = candidates(&rates, extra)
        .into_iter()
        .map(|f| variant(&rates, f))
        .collect();
    let best = variants
        .iter()
        .min_by(|a, b| {
            let same = (a.f_sum2_hz - b.f_sum2_hz).abs() <= 1e-9 * a.f_sum2_hz;
            if same {
                a.l_sum.cmp(&b.l_sum)
            } else {
                a.f_sum2_hz.total_cmp(&b.f_sum2_hz)
            }
        })
        .cloned()
        .ok_or("no candidate cycle")?;
    let program = program::slots(&best, sensors);
    Ok(RatePlan {
        f_sum_hz: rates.iter().sum(),
        variants,
        best,
        program,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATES: [f64; 7] = [15.0, 25.0, 27.0, 31.0, 35.0, 40.0, 60.0];

    #[test]
    fn table_4_1() {
        // (f_min, l, f_Σ1, K1, l_Σ) as printed, except row 10's ratio: 420/233 = 1.8026, not 1.806.
        let rows: [(f64, [u32; 7], f64, f64, u32); 10] = [
            (15.0, [1, 2, 2, 3, 3, 3, 4], 270.0, 1.159, 18),
            (15.5, [1, 2, 2, 2, 3, 3, 4], 263.5, 1.131, 17),
            (16.0, [1, 2, 2, 2, 3, 3, 4], 272.0, 1.167, 17),
            (16.5, [1, 2, 2, 2, 3, 3, 4], 280.5, 1.204, 17),
            (17.0, [1, 2, 2, 2, 3, 3, 4], 289.0, 1.24, 17),
            (18.0, [1, 2, 2, 2, 2, 3, 4], 288.0, 1.236, 16),
            (19.0, [1, 2, 2, 2, 2, 3, 4], 304.0, 1.305, 16),
            (20.0, [1, 2, 2, 2, 2, 2, 3], 280.0, 1.202, 14),
            (30.0, [1, 1, 1, 2, 2, 2, 2], 330.0, 1.416, 11),
            (60.0, [1, 1, 1, 1, 1, 1, 1], 420.0, 1.8026, 7),
        ];
        for (f_min, l, f1, k1, l_sum) in rows {
            let v = variant(&RATES, f_min);
            assert_eq!(v.polls, l, "f_min {f_min}");
            assert_eq!(v.l_sum, l_sum);
            assert!((v.f_sum1_hz - f1).abs() < 1e-9, "{f_min}: {}", v.f_sum1_hz);
            assert!((v.ratio1 - k1).abs() < 6e-4, "{f_min}: {}", v.ratio1);
        }
    }

    #[test]
    fn never_worse_than_tables_4_2_and_4_3() {
        // Author's K_D2 of variants 1, 2, 6, 8 as the exact q_max/q ratios of Table 4.2 (printed
        // 1.33, 1.18, 1.13, 1.14), and f_Σ2/f_Σ as printed in Table 4.3 (products of rounded
        // factors, hence the 5e-3). Variants 9 and 10 are "lossless" in the text, but two polls
        // in 11 slots cannot be: 9 is 12/11 at best.
        for (f_min, k_d2, ratio2) in [
            (15.0, 12.0 / 9.0, 1.541),
            (15.5, 10.0 / 8.5, 1.335),
            (18.0, 9.0 / 8.0, 1.397),
            (20.0, 8.0 / 7.0, 1.37),
            (60.0, 1.0, 1.806),
        ] {
            let v = variant(&RATES, f_min);
            assert!(v.k_d2 <= k_d2 + 1e-12, "{f_min}: {}", v.k_d2);
            assert!(
                v.f_sum2_hz / 233.0 <= ratio2 + 5e-3,
                "{f_min}: {}",
                v.f_sum2_hz
            );
        }
        // Variant 1 is strictly better than the author's placement.
        assert!((variant(&RATES, 15.0).k_d2 - 7.0 / 6.0).abs() < 1e-12);
        assert!((variant(&RATES, 30.0).k_d2 - 12.0 / 11.0).abs() < 1e-12);
    }

    #[test]
    fn best_plan_and_every_sensor_keeps_its_rate() {
        let sensors: Vec<Sensor> = RATES
            .iter()
            .enumerate()
            .map(|(i, f)| Sensor {
                name: format!("s{}", i + 1),
                rate_hz: *f,
            })
            .collect();
        let plan = plan(&sensors, &[]).unwrap();
        assert_eq!(plan.f_sum_hz, 233.0);
        // 31 Hz: 10 slots, every spacing an integer, 310 Hz, as good as optimally placed №2
        // (263.5·20/17 = 310) with fewer slots.
        assert!((plan.best.f_min_hz - 31.0).abs() < 1e-12, "{:?}", plan.best);
        assert_eq!(plan.best.l_sum, 10);
        assert!((plan.best.f_sum2_hz - 310.0).abs() < 1e-9);
        assert!(plan
            .variants
            .iter()
            .any(|v| (v.f_min_hz - 15.5).abs() < 1e-12));
        assert!(plan
            .variants
            .iter()
            .all(|v| v.f_sum2_hz >= plan.best.f_sum2_hz - 1e-9));
        // The program at its slot rate polls each sensor at least at its rate.
        let cycle = plan.best.l_sum as f64 / plan.best.f_sum2_hz;
        for sensor in &sensors {
            let times: Vec<f64> = plan
                .program
                .iter()
                .filter(|s| s.sensor == sensor.name)
                .map(|s| s.time_s)
                .collect();
            let mut worst: f64 = 0.0;
            for (i, t) in times.iter().enumerate() {
                let next = times.get(i + 1).copied().unwrap_or(times[0] + cycle);
                worst = worst.max(next - t);
            }
            assert!(
                worst <= 1.0 / sensor.rate_hz + 1e-9,
                "{}: {worst}",
                sensor.name
            );
        }
    }

    #[test]
    fn candidates_are_the_breakpoints() {
        let c = candidates(&[15.0, 31.0], &[]);
        assert_eq!(c, vec![15.0, 15.5, 31.0]);
        let c = candidates(&[10.0, 10.0], &[12.0, 5.0]);
        assert_eq!(c, vec![10.0]);
    }
}

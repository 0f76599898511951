//! Error figures of one estimator against the truth: attitude RMS and maximum, position and
//! velocity error at fixed times, the least-squares growth coefficient c of `err = c·t²` (the
//! dissertation's figure of merit, §6.5), the error as a share of the distance travelled, and the
//! largest change of the error from one output to the next (a jump the motion cannot explain).

use serde::{Deserialize, Serialize};

use shmfusion_estimators::attitude::wrap_pi;

/// The times the position and velocity errors are reported at, s from the estimator's start.
pub const CHECKPOINTS_S: [f64; 4] = [10.0, 30.0, 60.0, 300.0];

/// How far short of a checkpoint a run may end and still report it, s.
const REACHED_S: f64 = 0.5;

/// One output's errors (estimate − truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorSample {
    pub t_s: f64,
    /// Roll, pitch and yaw errors, rad, wrapped into (−π, π].
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// ‖v̂ − v‖, m/s; `None` when the estimator has no velocity.
    pub velocity: Option<f64>,
    /// ‖p̂ − p‖, m; `None` when the estimator has no position.
    pub position: Option<f64>,
    /// Distance the truth travelled since the start of the file, m.
    pub distance_m: f64,
    /// The output's status bits (as in the fused-state payload).
    pub status: u32,
}

/// What [`summarise`] reports over.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    /// Attitude statistics start this long after the estimator's first output, s.
    pub skip_s: f64,
    /// c is fitted over the first this-many seconds, s.
    pub fit_s: f64,
}

/// Position and velocity error at one checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub t_s: f64,
    /// The largest of the roll, pitch and yaw errors, degrees.
    pub attitude_deg: Option<f64>,
    pub position_m: Option<f64>,
    pub velocity_m_s: Option<f64>,
}

/// The figures of one estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub estimator: String,
    pub outputs: usize,
    /// Time of the first and last output, s (file time).
    pub first_s: f64,
    pub last_s: f64,
    pub roll_rms_deg: f64,
    pub roll_max_deg: f64,
    pub pitch_rms_deg: f64,
    pub pitch_max_deg: f64,
    pub yaw_rms_deg: f64,
    pub yaw_max_deg: f64,
    pub checkpoints: Vec<Checkpoint>,
    /// Least-squares c of ‖p̂ − p‖ = c·t² over the fit window, m/s²; t from the first output.
    pub growth_c_m_s2: Option<f64>,
    pub growth_window_s: f64,
    /// Final position error as a percentage of the distance travelled (none below 1 m).
    pub error_percent_of_distance: Option<f64>,
    pub distance_m: f64,
    /// Largest change of any Euler-angle error between consecutive outputs, degrees.
    pub largest_jump_deg: f64,
    /// Largest change of the position error between consecutive outputs, m.
    pub largest_jump_m: Option<f64>,
    /// Outputs flagged as a divergence reset.
    pub resets: usize,
}

/// Root mean square and largest magnitude of `values` (0 for none).
fn rms_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for v in values {
        sum += v * v;
        max = max.max(v.abs());
        n += 1;
    }
    if n == 0 {
        (0.0, 0.0)
    } else {
        ((sum / n as f64).sqrt(), max)
    }
}

/// Least-squares c of `e = c·t²` over `(t, e)`: `c = Σ e·t² / Σ t⁴`.
pub fn growth_coefficient(points: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let (mut num, mut den) = (0.0, 0.0);
    for (t, e) in points {
        num += e * t * t;
        den += t.powi(4);
    }
    (den > 0.0).then(|| num / den)
}

/// The figures of `series` (one estimator's outputs in time order).
pub fn summarise(estimator: &str, series: &[ErrorSample], window: Window) -> Summary {
    let first_s = series.first().map_or(0.0, |s| s.t_s);
    let last_s = series.last().map_or(0.0, |s| s.t_s);
    let kept = || {
        series
            .iter()
            .filter(move |s| s.t_s - first_s >= window.skip_s)
    };
    let deg = |(rms, max): (f64, f64)| (rms.to_degrees(), max.to_degrees());
    let (roll_rms_deg, roll_max_deg) = deg(rms_max(kept().map(|s| s.roll)));
    let (pitch_rms_deg, pitch_max_deg) = deg(rms_max(kept().map(|s| s.pitch)));
    let (yaw_rms_deg, yaw_max_deg) = deg(rms_max(kept().map(|s| s.yaw)));
    let checkpoints = CHECKPOINTS_S
        .iter()
        .map(|&t| {
            // The newest output at or before the checkpoint, if the run reaches it (a run of
            // 300 s ends one output period short of 300 s: within REACHED_S counts).
            let at = series
                .iter()
                .take_while(|s| s.t_s - first_s <= t + 1e-9)
                .last()
                .filter(|_| last_s - first_s >= t - REACHED_S);
            Checkpoint {
                t_s: t,
                attitude_deg: at.map(|s| {
                    s.roll
                        .abs()
                        .max(s.pitch.abs())
                        .max(s.yaw.abs())
                        .to_degrees()
                }),
                position_m: at.and_then(|s| s.position),
                velocity_m_s: at.and_then(|s| s.velocity),
            }
        })
        .collect();
    let growth_c_m_s2 = growth_coefficient(series.iter().filter_map(|s| {
        let t = s.t_s - first_s;
        (t > 0.0 && t <= window.fit_s)
            .then_some(s.position.map(|e| (t, e)))
            .flatten()
    }));
    let last = series.last();
    let distance_m =
        last.map_or(0.0, |s| s.distance_m) - series.first().map_or(0.0, |s| s.distance_m);
    let error_percent_of_distance = last
        .and_then(|s| s.position)
        .filter(|_| distance_m >= 1.0)
        .map(|e| 100.0 * e / distance_m);
    let mut largest_jump_deg = 0.0f64;
    let mut largest_jump_m: Option<f64> = None;
    for pair in series.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        for (x, y) in [(a.roll, b.roll), (a.pitch, b.pitch), (a.yaw, b.yaw)] {
            largest_jump_deg = largest_jump_deg.max(wrap_pi(y - x).abs().to_degrees());
        }
        if let (Some(x), Some(y)) = (a.position, b.position) {
            largest_jump_m = Some(largest_jump_m.unwrap_or(0.0).max((y - x).abs()));
        }
    }
    Summary {
        estimator: estimator.to_string(),
        outputs: series.len(),
        first_s,
        last_s,
        roll_rms_deg,
        roll_max_deg,
        pitch_rms_deg,
        pitch_max_deg,
        yaw_rms_deg,
        yaw_max_deg,
        checkpoints,
        growth_c_m_s2,
        growth_window_s: window.fit_s,
        error_percent_of_distance,
        distance_m,
        largest_jump_deg,
        largest_jump_m,
        resets: series
            .iter()
            .filter(|s| s.status & shm_types::STATUS_DIVERGED_RESET != 0)
            .count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, yaw: f64, position: f64) -> ErrorSample {
        ErrorSample {
            t_s,
            roll: 0.0,
            pitch: 0.0,
            yaw,
            velocity: Some(0.0),
            position: Some(position),
            distance_m: t_s,
            status: 0,
        }
    }

    #[test]
    fn a_quadratic_error_gives_its_coefficient_and_checkpoints() {
        // e = 0.012 t², 10 Hz for 100 s.
        let series: Vec<_> = (0..=1000)
            .map(|i| {
                let t = i as f64 * 0.1;
                sample(t, 0.0, 0.012 * t * t)
            })
            .collect();
        let s = summarise(
            "lns",
            &series,
            Window {
                skip_s: 0.0,
                fit_s: 60.0,
            },
        );
        assert!((s.growth_c_m_s2.unwrap() - 0.012).abs() < 1e-12);
        assert!((s.checkpoints[0].position_m.unwrap() - 1.2).abs() < 1e-9);
        assert!((s.checkpoints[2].position_m.unwrap() - 43.2).abs() < 1e-9);
        assert_eq!(s.checkpoints[3].position_m, None, "the run ends at 100 s");
        assert!((s.error_percent_of_distance.unwrap() - 120.0).abs() < 1e-9);
        assert!(
            (s.largest_jump_m.unwrap() - 0.012 * (100f64.powi(2) - 99.9f64.powi(2))).abs() < 1e-9
        );
    }

    #[test]
    fn attitude_statistics_and_jumps_wrap() {
        let series = vec![
            sample(0.0, 3.1, 0.0),
            sample(1.0, -3.1, 0.0),
            sample(2.0, 0.0, 0.0),
        ];
        let s = summarise(
            "x",
            &series,
            Window {
                skip_s: 0.5,
                fit_s: 60.0,
            },
        );
        // The first sample is skipped; across ±π the jump is 0.083 rad, not 6.2.
        assert!((s.yaw_max_deg - 3.1f64.to_degrees()).abs() < 1e-9);
        assert!((s.yaw_rms_deg - (3.1f64.powi(2) / 2.0).sqrt().to_degrees()).abs() < 1e-9);
        assert!((s.largest_jump_deg - 3.1f64.to_degrees()).abs() < 1e-9);
        assert!(s.largest_jump_deg < 178.0);
    }
}

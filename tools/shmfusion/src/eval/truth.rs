//! The simulator file's truth as a time series, looked up at any instant: linear between the
//! records for velocity and position, spherical for the attitude. Estimators output at their
//! ticks, which need not be sample instants (a jittered packet rate, an estimator slower than
//! the IMU), so the truth is interpolated rather than taken from the nearest record.

use nalgebra::{UnitQuaternion, Vector3};
use shmfusion_sim::Truth;

/// Truth records in time order (one per distinct instant).
pub struct TruthSeries {
    records: Vec<Truth>,
    /// Distance travelled along the path up to each record, m.
    distance_m: Vec<f64>,
}

/// The truth at one instant.
#[derive(Debug, Clone, Copy)]
pub struct TruthAt {
    pub attitude: UnitQuaternion<f64>,
    pub velocity: Vector3<f64>,
    pub position: Vector3<f64>,
    pub distance_m: f64,
}

impl TruthSeries {
    /// From records in file order; records at the same instant (several sensors sampled
    /// together) are kept once.
    pub fn new(mut records: Vec<Truth>) -> Self {
        records.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        records.dedup_by(|b, a| a.t_s == b.t_s);
        let mut distance_m = Vec::with_capacity(records.len());
        let mut total = 0.0;
        for (i, r) in records.iter().enumerate() {
            if i > 0 {
                total += (r.position_m - records[i - 1].position_m).norm();
            }
            distance_m.push(total);
        }
        Self {
            records,
            distance_m,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The truth at `t_s`, or `None` outside the records' span.
    pub fn at(&self, t_s: f64) -> Option<TruthAt> {
        let first = self.records.first()?;
        let last = self.records.last()?;
        if !(first.t_s..=last.t_s).contains(&t_s) {
            return None;
        }
        let after = self.records.partition_point(|r| r.t_s < t_s);
        let b = after.min(self.records.len() - 1);
        let a = b.saturating_sub(1);
        let (ra, rb) = (&self.records[a], &self.records[b]);
        let span = rb.t_s - ra.t_s;
        let u = if span > 0.0 {
            ((t_s - ra.t_s) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let lerp = |x: &Vector3<f64>, y: &Vector3<f64>| x + (y - x) * u;
        Some(TruthAt {
            attitude: ra.attitude.slerp(&rb.attitude, u),
            velocity: lerp(&ra.velocity_m_s, &rb.velocity_m_s),
            position: lerp(&ra.position_m, &rb.position_m),
            distance_m: self.distance_m[a] + (self.distance_m[b] - self.distance_m[a]) * u,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(t_s: f64, x: f64, yaw: f64) -> Truth {
        Truth {
            t_s,
            attitude: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            euler_rad: Vector3::new(0.0, 0.0, yaw),
            angular_rate_rad_s: Vector3::zeros(),
            specific_force_m_s2: Vector3::zeros(),
            acceleration_m_s2: Vector3::zeros(),
            velocity_m_s: Vector3::new(x, 0.0, 0.0),
            position_m: Vector3::new(x, 0.0, 0.0),
        }
    }

    #[test]
    fn interpolates_between_records_and_refuses_outside() {
        let series = TruthSeries::new(vec![
            truth(0.0, 0.0, 0.0),
            truth(1.0, 2.0, 0.2),
            truth(1.0, 2.0, 0.2),
            truth(2.0, 2.0, 0.4),
        ]);
        let mid = series.at(0.5).unwrap();
        assert!((mid.position.x - 1.0).abs() < 1e-12);
        assert!((mid.attitude.euler_angles().2 - 0.1).abs() < 1e-12);
        assert!((series.at(2.0).unwrap().distance_m - 2.0).abs() < 1e-12);
        assert!(series.at(-0.1).is_none() && series.at(2.1).is_none());
    }
}

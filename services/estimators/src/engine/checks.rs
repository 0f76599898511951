//! The first thing every sample meets: non-finite numbers and values no sensor of its kind can
//! produce are rejected here, before calibration, pre-filters or any estimator.

use crate::plausibility::{within, ImuLimits};
use shm_types::rules::{self, Bounds};
use std::f64::consts::{FRAC_PI_2, PI};

use super::sample::Sample;

/// Plausible ranges of every input: the `plausible` severity of the one limits table
/// ([`shm_types::rules`]), which the health monitor's corrupt ranges contain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputLimits {
    pub imu: ImuLimits,
    pub max_magnetic_field_ut: f64,
    /// Air temperature range the speed-of-sound model is meant for, °C.
    pub temperature_c: (f64, f64),
    /// Air pressure range from the Dead Sea to a high plateau, with margin, Pa.
    pub pressure_pa: (f64, f64),
    /// Longest range an ultrasonic ranger measures, m.
    pub max_range_m: f64,
    /// Fastest a ground robot's GNSS velocity may be, m/s.
    pub max_gnss_speed_m_s: f64,
    /// Fastest a ground robot's wheels may turn (rim speed), m/s.
    pub max_wheel_speed_m_s: f64,
}

fn pair(b: Bounds) -> (f64, f64) {
    (b.low, b.high)
}

impl Default for InputLimits {
    fn default() -> Self {
        Self {
            imu: ImuLimits::default(),
            max_magnetic_field_ut: rules::MAGNETIC_FIELD_UT.plausible.high,
            temperature_c: pair(rules::AIR_TEMPERATURE_C.plausible),
            pressure_pa: pair(rules::AIR_PRESSURE_PA.plausible),
            max_range_m: rules::RANGE_M.plausible.high,
            max_gnss_speed_m_s: rules::GNSS_VELOCITY_M_S.plausible.high,
            max_wheel_speed_m_s: rules::WHEEL_SPEED_M_S.plausible.high,
        }
    }
}

fn in_range(x: f64, (low, high): (f64, f64)) -> bool {
    x.is_finite() && (low..=high).contains(&x)
}

impl InputLimits {
    /// Whether `sample` is finite and plausible.
    pub fn accepts(&self, sample: &Sample) -> bool {
        let height = pair(rules::GNSS_HEIGHT_M.plausible);
        sample.t_s().is_finite()
            && match sample {
                Sample::Imu(s) => self.imu.accepts(&s.specific_force, &s.angular_rate),
                Sample::Magnetometer(s) => within(&s.field_ut, self.max_magnetic_field_ut),
                Sample::Climate(s) => {
                    in_range(s.temperature_c, self.temperature_c)
                        && in_range(s.pressure_pa, self.pressure_pa)
                        && rules::HUMIDITY_PERCENT
                            .plausible
                            .contains(s.humidity_percent)
                }
                Sample::Ultrasonic(s) => {
                    !s.valid
                        || (in_range(s.distance_m, (0.0, self.max_range_m))
                            && s.counter_period_s.is_finite()
                            && s.counter_period_s > 0.0)
                }
                Sample::Gnss(s) => {
                    !s.has_fix
                        || (in_range(s.latitude_rad, (-FRAC_PI_2, FRAC_PI_2))
                            && in_range(s.longitude_rad, (-PI, PI))
                            && in_range(s.height_m, height)
                            && within(&s.velocity_ned_m_s, self.max_gnss_speed_m_s)
                            && [
                                s.horizontal_accuracy_m,
                                s.vertical_accuracy_m,
                                s.speed_accuracy_m_s,
                            ]
                            .iter()
                            .all(|a| a.is_finite() && *a >= 0.0))
                }
                Sample::Odometry(s) => {
                    let wheels = (-self.max_wheel_speed_m_s, self.max_wheel_speed_m_s);
                    [s.left_speed_m_s, s.right_speed_m_s, s.forward_speed_m_s]
                        .iter()
                        .all(|v| in_range(*v, wheels))
                        && self.imu.max_angular_rate_rad_s >= s.yaw_rate_rad_s.abs()
                }
            }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::engine::sample::{ClimateSample, ImuSample, MagSample};

    #[test]
    fn rejects_non_finite_and_implausible_samples() {
        let limits = InputLimits::default();
        let imu = |f: Vector3<f64>, t_s: f64| {
            Sample::Imu(ImuSample {
                t_s,
                specific_force: f,
                angular_rate: Vector3::zeros(),
                temperature_c: f64::NAN,
            })
        };
        assert!(limits.accepts(&imu(Vector3::new(0.0, 0.0, 9.8), 1.0)));
        assert!(!limits.accepts(&imu(Vector3::new(0.0, 0.0, 9.8), f64::NAN)));
        assert!(!limits.accepts(&imu(Vector3::new(f64::INFINITY, 0.0, 9.8), 1.0)));
        assert!(!limits.accepts(&imu(Vector3::new(0.0, 0.0, 1e4), 1.0)));
        let mag = Sample::Magnetometer(MagSample {
            t_s: 0.0,
            field_ut: Vector3::new(1e5, 0.0, 0.0),
        });
        assert!(!limits.accepts(&mag));
        let climate = |humidity_percent| {
            Sample::Climate(ClimateSample {
                t_s: 0.0,
                temperature_c: 20.0,
                pressure_pa: 101_325.0,
                humidity_percent,
            })
        };
        assert!(limits.accepts(&climate(50.0)));
        assert!(!limits.accepts(&climate(f64::NAN)));
        assert!(!limits.accepts(&climate(120.0)));
    }
}

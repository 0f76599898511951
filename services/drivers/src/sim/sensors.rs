//! What each simulated sensor reads. Noise-free: the error models come with the full simulator.

use nalgebra::Vector3;
use shm_types::{ClimateSample, FixKind, GnssFix, ImuSample, MagSample, RangeSample};

use super::environment::{self, GRAVITY_M_S2};
use super::motion::body_state;

/// Seconds from the motion epoch to `t_ns`.
pub fn motion_time(epoch_ns: u64, t_ns: u64) -> f64 {
    (t_ns as i128 - epoch_ns as i128) as f64 * 1e-9
}

/// The IMU at motion time `t_s`: specific force and angular rate in the body frame. The body
/// does not translate, so the specific force is the reaction to gravity, (0, 0, +g) rotated
/// into the body.
pub fn imu(t_s: f64) -> ImuSample {
    let state = body_state(t_s);
    let to_body = state.attitude().inverse();
    let f = to_body * Vector3::new(0.0, 0.0, GRAVITY_M_S2);
    let (temperature_c, _, _) = environment::air(t_s);
    ImuSample {
        specific_force_m_s2: f.into(),
        angular_rate_rad_s: state.body_rate().into(),
        temperature_c: temperature_c + 5.0, // the die runs warmer than the air
        ..Default::default()
    }
}

/// The magnetometer at `t_s`: Earth's field in the body frame, µT.
pub fn magnetometer(t_s: f64) -> MagSample {
    let to_body = body_state(t_s).attitude().inverse();
    MagSample {
        field_ut: (to_body * environment::earth_field()).into(),
        ..Default::default()
    }
}

pub fn climate(t_s: f64) -> ClimateSample {
    let (temperature_c, pressure_pa, humidity_percent) = environment::air(t_s);
    ClimateSample {
        temperature_c,
        pressure_pa,
        humidity_percent,
        ..Default::default()
    }
}

/// Settings of the simulated ultrasonic ranger (a 40 kHz time-of-flight sensor).
#[derive(Debug, Clone, Copy)]
pub struct RangerSettings {
    /// Echo counter period, s (1 µs on the dissertation's device).
    pub counter_period_s: f64,
    /// Speed of sound the driver assumes when it converts counts to metres, m/s. The fusion
    /// daemon compensates for the real air from the climate sensor.
    pub assumed_speed_of_sound_m_s: f64,
    pub min_range_m: f64,
    pub max_range_m: f64,
}

impl Default for RangerSettings {
    fn default() -> Self {
        Self {
            counter_period_s: 1e-6,
            assumed_speed_of_sound_m_s: environment::speed_of_sound(20.0),
            min_range_m: 0.02,
            max_range_m: 6.0,
        }
    }
}

/// The ranger at `t_s`: the echo count the true distance and air give, converted back with the
/// assumed speed of sound.
pub fn ultrasonic(t_s: f64, settings: &RangerSettings) -> RangeSample {
    let distance = environment::target_distance(t_s);
    let (temperature_c, _, _) = environment::air(t_s);
    let round_trip_s = 2.0 * distance / environment::speed_of_sound(temperature_c);
    let echo_count = (round_trip_s / settings.counter_period_s).round() as u64;
    let measured =
        echo_count as f64 * settings.counter_period_s * settings.assumed_speed_of_sound_m_s / 2.0;
    RangeSample {
        echo_count,
        counter_period_s: settings.counter_period_s,
        speed_of_sound_m_s: settings.assumed_speed_of_sound_m_s,
        distance_m: measured,
        valid: (settings.min_range_m..=settings.max_range_m).contains(&measured),
        ..Default::default()
    }
}

/// The GNSS receiver: the robot stands at the site, so the fix is the site with the accuracy of
/// the dissertation's budget (§2.3: 6.3 m horizontal, 0.09 m/s).
pub fn gnss(_t_s: f64) -> GnssFix {
    GnssFix {
        latitude_rad: environment::SITE_LATITUDE_DEG.to_radians(),
        longitude_rad: environment::SITE_LONGITUDE_DEG.to_radians(),
        height_m: environment::SITE_HEIGHT_M,
        velocity_ned_m_s: [0.0; 3],
        horizontal_accuracy_m: 6.3,
        vertical_accuracy_m: 9.5,
        speed_accuracy_m_s: 0.09,
        fix_kind: FixKind::Fix3d as u32,
        satellites: 9,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shmfusion_estimators::attitude::{tilt_from_specific_force, yaw_from_magnetic_field};

    #[test]
    fn imu_and_magnetometer_agree_with_the_motion() {
        for i in 0..400 {
            let t = i as f64 * 0.05;
            let truth = body_state(t).euler;
            let f = Vector3::from(imu(t).specific_force_m_s2);
            assert!((f.norm() - GRAVITY_M_S2).abs() < 1e-9);
            let (roll, pitch) = tilt_from_specific_force(&f).unwrap();
            assert!((roll - truth[0]).abs() < 1e-9 && (pitch - truth[1]).abs() < 1e-9);
            let yaw =
                yaw_from_magnetic_field(&Vector3::from(magnetometer(t).field_ut), roll, pitch)
                    .unwrap();
            assert!((yaw - truth[2]).abs() < 1e-9, "t={t}");
        }
    }

    #[test]
    fn the_ranger_quantises_to_its_counter_and_flags_its_limits() {
        let settings = RangerSettings::default();
        let r = ultrasonic(0.0, &settings);
        assert!(r.valid);
        assert!((r.distance_m - 1.5).abs() < 0.01, "{}", r.distance_m);
        let near = RangerSettings {
            min_range_m: 2.0,
            ..settings
        };
        assert!(!ultrasonic(0.0, &near).valid);
    }
}

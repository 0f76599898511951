//! The simulated robot's surroundings: gravity, Earth's field, the air, the ultrasonic target and
//! the test site. Values are those of the dissertation's site and nominal conditions.

use std::f64::consts::TAU;

use nalgebra::Vector3;

/// Gravity measured at the dissertation's calibration site, m/s² (L5689). The simulator uses the
/// configuration's site gravity ([`default_gravity`] unless configured), which the estimators
/// use too; this is the measurement it is checked against.
pub const MEASURED_GRAVITY_M_S2: f64 = 9.8106;

/// The default local gravity: the WGS-84 normal gravity at the test site, m/s².
pub fn default_gravity() -> f64 {
    shmfusion_estimators::gravity::default_gravity()
}

/// Earth's magnetic field in the navigation frame (ENU), µT: horizontal 18.964 µT toward north,
/// vertical 46.962 µT downward (B_h, B_v of L6007; declination ignored).
pub const EARTH_FIELD_ENU_UT: [f64; 3] = [0.0, 18.964, -46.962];

/// Test site: Kyiv, φ = 50.21°, λ = 30.3° (§5.4.3), at 180 m ellipsoidal height.
pub const SITE_LATITUDE_DEG: f64 = 50.21;
pub const SITE_LONGITUDE_DEG: f64 = 30.3;
pub const SITE_HEIGHT_M: f64 = 180.0;

/// The dissertation's nominal conditions (§2.2.1): 20 °C, 99.992 kPa, 65 % RH.
pub const NOMINAL_TEMPERATURE_C: f64 = 20.0;
pub const NOMINAL_PRESSURE_PA: f64 = 99_992.0;
pub const NOMINAL_HUMIDITY_PERCENT: f64 = 65.0;

/// Period of the slow drift of the air, s.
const AIR_DRIFT_PERIOD_S: f64 = 600.0;

pub fn earth_field() -> Vector3<f64> {
    Vector3::from(EARTH_FIELD_ENU_UT)
}

/// The air at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    pub temperature_c: f64,
    pub pressure_pa: f64,
    pub humidity_percent: f64,
}

/// The air at `t_s`: the nominal conditions drifting slowly (±0.5 °C, ±20 Pa, ±2 % RH over ten
/// minutes), so the climate sensor and the speed of sound have something to follow.
pub fn air(t_s: f64) -> Air {
    let slow = (TAU * t_s / AIR_DRIFT_PERIOD_S).sin();
    Air {
        temperature_c: NOMINAL_TEMPERATURE_C + 0.5 * slow,
        pressure_pa: NOMINAL_PRESSURE_PA + 20.0 * slow,
        humidity_percent: NOMINAL_HUMIDITY_PERCENT + 2.0 * slow,
    }
}

/// Speed of sound in `air`, m/s: the combined model (2.27) for −30…+80 °C without wind,
/// V = 330.95 + 0.584·t + 0.1606·(t + 273)·W/P, W a fraction and P in kPa (§2.5).
pub fn speed_of_sound(air: &Air) -> f64 {
    let t = air.temperature_c;
    let w = air.humidity_percent / 100.0;
    let p_kpa = air.pressure_pa / 1000.0;
    330.95 + 0.584 * t + 0.1606 * (t + 273.0) * w / p_kpa
}

/// The speed of sound a ranger assumes when it cannot see the air: the indoor reduced model
/// (2.30, −30…+80 °C) at 20 °C, V = 331.235 + 0.5851·20 m/s.
pub fn nominal_speed_of_sound() -> f64 {
    331.235 + 0.5851 * NOMINAL_TEMPERATURE_C
}

/// True one-way distance to the ultrasonic target at `t_s`, m: a wall 1.5 m ahead that the
/// robot's sway brings 0.3 m closer and farther with a 10 s period.
pub fn target_distance(t_s: f64) -> f64 {
    1.5 + 0.3 * (TAU * t_s / 10.0).sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (2.27) at the nominal conditions equals (2.30), which was derived from it (§2.6).
    #[test]
    fn the_reduced_model_agrees_at_nominal_conditions() {
        let nominal = Air {
            temperature_c: 20.0,
            pressure_pa: 99_992.0,
            humidity_percent: 65.0,
        };
        assert!((speed_of_sound(&nominal) - nominal_speed_of_sound()).abs() < 0.01);
    }
}

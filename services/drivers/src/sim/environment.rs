//! The simulated robot's surroundings: Earth's field, air, the ultrasonic target and the GNSS
//! antenna position. Values are those of the dissertation's test site (Kyiv).

use std::f64::consts::TAU;

use nalgebra::Vector3;

/// Local gravity at the dissertation's calibration site, m/s² (L5689).
pub const GRAVITY_M_S2: f64 = 9.8106;

/// Earth's magnetic field in the navigation frame (ENU), µT: horizontal 18.964 µT toward north,
/// vertical 46.962 µT downward (digest fusion-lns.md, T12; declination ignored).
pub const EARTH_FIELD_ENU_UT: [f64; 3] = [0.0, 18.964, -46.962];

/// Test site: Kyiv, φ = 50.21°, λ = 30.3° (§5.4.3), at 180 m ellipsoidal height.
pub const SITE_LATITUDE_DEG: f64 = 50.21;
pub const SITE_LONGITUDE_DEG: f64 = 30.3;
pub const SITE_HEIGHT_M: f64 = 180.0;

pub fn earth_field() -> Vector3<f64> {
    Vector3::from(EARTH_FIELD_ENU_UT)
}

/// Air at time `t_s`: (temperature °C, pressure Pa, relative humidity %), drifting slowly.
pub fn air(t_s: f64) -> (f64, f64, f64) {
    let slow = (TAU * t_s / 600.0).sin();
    (
        20.0 + 0.5 * slow,
        101_325.0 + 20.0 * slow,
        45.0 + 2.0 * slow,
    )
}

/// Speed of sound, m/s, for air at `temperature_c`: the dissertation's linear fit for −10…+30 °C,
/// V = 331.26 + 0.592·t (§2.4, L2113).
pub fn speed_of_sound(temperature_c: f64) -> f64 {
    331.26 + 0.592 * temperature_c
}

/// True one-way distance to the ultrasonic target at `t_s`, m: a wall 1.5 m ahead that the
/// robot's sway brings 0.3 m closer and farther with a 10 s period.
pub fn target_distance(t_s: f64) -> f64 {
    1.5 + 0.3 * (TAU * t_s / 10.0).sin()
}

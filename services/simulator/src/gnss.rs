//! The simulated GNSS receiver: the true position and velocity with the error budget of §2.3
//! (Table 2.1: 6.3 m pseudorange, 0.09 m/s pseudo-velocity, σ per axis at unit DOP), and outages.
//!
//! The position error is a first-order Markov process per axis (the budget's largest terms,
//! ionosphere and troposphere residuals, change over minutes, not from fix to fix); the velocity
//! error is white.
//!
//! Outage policy (no NaN is ever published): during an outage `fix_kind` is
//! [`FixKind::None`], `satellites` 0, and every position, velocity and accuracy field 0.

use nalgebra::Vector3;
use rand_chacha::ChaCha20Rng;
use shm_types::{FixKind, GnssFix};

use crate::environment::{SITE_HEIGHT_M, SITE_LATITUDE_DEG, SITE_LONGITUDE_DEG};
use crate::noise::normal;
use crate::truth::Truth;

/// WGS-84 semi-major axis, m, and first eccentricity squared.
const WGS84_A_M: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// Periodic outages: none before `first_s`, then `duration_s` of no fix every `period_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outages {
    pub first_s: f64,
    pub period_s: f64,
    pub duration_s: f64,
}

impl Outages {
    pub fn contains(&self, t_s: f64) -> bool {
        if self.duration_s <= 0.0 || t_s < self.first_s {
            return false;
        }
        let since = t_s - self.first_s;
        if self.period_s > 0.0 {
            since % self.period_s < self.duration_s
        } else {
            since < self.duration_s
        }
    }
}

/// What the receiver is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssSettings {
    /// One-sigma position error per axis (east, north, up), m.
    pub position_sigma_m: [f64; 3],
    /// Correlation time of the position error, s.
    pub position_correlation_s: f64,
    /// One-sigma velocity error per axis, m/s.
    pub velocity_sigma_m_s: f64,
    pub satellites: u32,
    pub outages: Option<Outages>,
}

/// One running receiver.
#[derive(Debug, Clone)]
pub struct GnssSim {
    settings: GnssSettings,
    position_error: Vector3<f64>,
    rng: ChaCha20Rng,
}

impl GnssSim {
    pub fn new(settings: GnssSettings, mut rng: ChaCha20Rng) -> Self {
        let position_error =
            Vector3::from_fn(|i, _| settings.position_sigma_m[i] * normal(&mut rng));
        Self {
            settings,
            position_error,
            rng,
        }
    }

    pub fn settings(&self) -> &GnssSettings {
        &self.settings
    }

    pub fn sample(&mut self, truth: &Truth, dt: f64) -> GnssFix {
        let s = &self.settings;
        // The error evolves during outages too: a receiver reacquiring sees the atmosphere of now.
        let phi = if s.position_correlation_s > 0.0 {
            (-dt / s.position_correlation_s).exp()
        } else {
            0.0
        };
        let step = (1.0 - phi * phi).sqrt();
        for i in 0..3 {
            self.position_error[i] =
                phi * self.position_error[i] + s.position_sigma_m[i] * step * normal(&mut self.rng);
        }
        let velocity_error = Vector3::from_fn(|_, _| s.velocity_sigma_m_s * normal(&mut self.rng));
        if s.outages.is_some_and(|o| o.contains(truth.t_s)) {
            return GnssFix {
                fix_kind: FixKind::None as u32,
                ..Default::default()
            };
        }
        let enu = truth.position_m + self.position_error;
        let velocity = truth.velocity_m_s + velocity_error;
        let (latitude_rad, longitude_rad, height_m) = geodetic(&enu);
        let horizontal =
            s.position_sigma_m[0].hypot(s.position_sigma_m[1]) / std::f64::consts::SQRT_2;
        GnssFix {
            latitude_rad,
            longitude_rad,
            height_m,
            velocity_ned_m_s: [velocity.y, velocity.x, -velocity.z],
            horizontal_accuracy_m: horizontal,
            vertical_accuracy_m: s.position_sigma_m[2],
            speed_accuracy_m_s: s.velocity_sigma_m_s,
            fix_kind: FixKind::Fix3d as u32,
            satellites: s.satellites,
            ..Default::default()
        }
    }
}

/// WGS-84 latitude, longitude (rad) and height (m) of an ENU offset from the site, on the local
/// tangent plane (exact to millimetres over a robot's few kilometres).
pub fn geodetic(enu: &Vector3<f64>) -> (f64, f64, f64) {
    let lat0 = SITE_LATITUDE_DEG.to_radians();
    let lon0 = SITE_LONGITUDE_DEG.to_radians();
    let w = (1.0 - WGS84_E2 * lat0.sin().powi(2)).sqrt();
    let meridian = WGS84_A_M * (1.0 - WGS84_E2) / w.powi(3) + SITE_HEIGHT_M;
    let normal = WGS84_A_M / w + SITE_HEIGHT_M;
    (
        lat0 + enu.y / meridian,
        lon0 + enu.x / (normal * lat0.cos()),
        SITE_HEIGHT_M + enu.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outages_repeat() {
        let o = Outages {
            first_s: 10.0,
            period_s: 60.0,
            duration_s: 5.0,
        };
        assert!(!o.contains(9.9));
        assert!(o.contains(10.0) && o.contains(14.9));
        assert!(!o.contains(15.1));
        assert!(o.contains(72.0));
    }

    #[test]
    fn one_degree_of_latitude_is_about_111_km() {
        let (lat, lon, h) = geodetic(&Vector3::new(0.0, 111_200.0, 3.0));
        assert!(((lat.to_degrees() - SITE_LATITUDE_DEG) - 1.0).abs() < 0.01);
        assert_eq!(lon, SITE_LONGITUDE_DEG.to_radians());
        assert_eq!(h, SITE_HEIGHT_M + 3.0);
    }
}

//! Local gravity from the site: the WGS-84 normal gravity (Somigliana's closed formula) at the
//! latitude, reduced to the height by the ellipsoidal free-air correction (NIMA TR8350.2,
//! eqs. 4-1 and 4-3). One value is used by the simulator and by every estimator, so the
//! accelerometer's reading at rest and what the filters take gravity to be agree.

/// WGS-84: normal gravity at the equator and at the poles, m/s².
const GAMMA_EQUATOR: f64 = 9.780_325_335_9;
/// Somigliana's constant k = (b·γ_p)/(a·γ_e) − 1.
const SOMIGLIANA_K: f64 = 0.001_931_852_652_41;
/// First eccentricity squared.
const E2: f64 = 0.006_694_379_990_13;
/// Semi-major axis, m.
const A: f64 = 6_378_137.0;
/// Flattening.
const F: f64 = 1.0 / 298.257_223_563;
/// m = ω²a²b/GM.
const M: f64 = 0.003_449_786_506_84;

/// The dissertation's site (Kyiv, §5.4.3): latitude, degrees, and ellipsoidal height, m.
pub const DEFAULT_SITE_LATITUDE_DEG: f64 = 50.21;
pub const DEFAULT_SITE_HEIGHT_M: f64 = 180.0;

/// Normal gravity at geodetic latitude `latitude_deg` and ellipsoidal height `height_m`, m/s².
pub fn normal_gravity(latitude_deg: f64, height_m: f64) -> f64 {
    let s2 = latitude_deg.to_radians().sin().powi(2);
    let on_ellipsoid = GAMMA_EQUATOR * (1.0 + SOMIGLIANA_K * s2) / (1.0 - E2 * s2).sqrt();
    let free_air =
        1.0 - 2.0 / A * (1.0 + F + M - 2.0 * F * s2) * height_m + 3.0 / (A * A) * height_m.powi(2);
    on_ellipsoid * free_air
}

/// Gravity at the dissertation's site, the default of the configuration's `[site]`.
pub fn default_gravity() -> f64 {
    normal_gravity(DEFAULT_SITE_LATITUDE_DEG, DEFAULT_SITE_HEIGHT_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// WGS-84's published values: 9.7803253359 at the equator, 9.8321849379 at the poles.
    #[test]
    fn the_ellipsoid_values_are_wgs84s() {
        assert!((normal_gravity(0.0, 0.0) - 9.780_325_335_9).abs() < 1e-10);
        assert!((normal_gravity(90.0, 0.0) - 9.832_184_937_9).abs() < 1e-9);
        assert!((normal_gravity(-90.0, 0.0) - 9.832_184_937_9).abs() < 1e-9);
        // 45°: Somigliana's formula evaluated independently (numpy): 9.806197769.
        assert!((normal_gravity(45.0, 0.0) - 9.806_197_769).abs() < 1e-9);
    }

    /// The free-air gradient is about −3.086 µm/s² per metre; at the dissertation's site the
    /// normal gravity is within 0.5 mm/s² of the 9.8106 it measured (L5689).
    #[test]
    fn height_reduces_gravity_and_the_site_agrees_with_the_measurement() {
        let gradient = (normal_gravity(50.0, 1000.0) - normal_gravity(50.0, 0.0)) / 1000.0;
        assert!((gradient + 3.086e-6).abs() < 0.01e-6, "{gradient}");
        assert!(
            (default_gravity() - 9.8106).abs() < 5e-4,
            "{}",
            default_gravity()
        );
    }
}

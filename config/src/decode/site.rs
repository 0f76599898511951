//! The top-level `[site]` table: where the robot is, for the one local gravity that the
//! simulator and every estimator use.
//!
//! ```toml
//! [site]
//! latitude_deg = 50.21    # geodetic latitude, −90…90
//! height_m = 180.0        # ellipsoidal height, −1000…10000 m
//! # gravity_m_s2 = 9.8106 # a measured value instead (then latitude and height are not used)
//! ```
//!
//! Without the table (or a key) the dissertation's site is taken. Gravity is the WGS-84 normal
//! gravity at latitude and height (`shmfusion_estimators::gravity`) unless given.

use crate::decode::fields::{Result, Section};
use crate::model::Site;

const SITE_KEYS: &[&str] = &["latitude_deg", "height_m", "gravity_m_s2"];
/// Gravity anywhere on or near the Earth's surface lies well inside this, m/s².
const GRAVITY_RANGE: std::ops::RangeInclusive<f64> = 9.7..=9.9;
const HEIGHT_RANGE: std::ops::RangeInclusive<f64> = -1000.0..=10_000.0;

/// Reads the top-level `[site]` table, or the default site without one.
pub(crate) fn decode(root: &Section<'_>) -> Result<Site> {
    let mut site = Site::default();
    let Some(table) = root.table("site")? else {
        return Ok(site);
    };
    table.deny_unknown(SITE_KEYS, "the [site] table")?;
    let checked =
        |name: &str, range: std::ops::RangeInclusive<f64>, what: &str| match table.number(name)? {
            Some((field, x)) if !(x.is_finite() && range.contains(&x)) => Err(field.error(
                &table.doc,
                format!("{what} must be within {}…{}", range.start(), range.end()),
            )),
            found => Ok(found.map(|(_, x)| x)),
        };
    if let Some(x) = checked("latitude_deg", -90.0..=90.0, "latitude (degrees)")? {
        site.latitude_deg = x;
    }
    if let Some(x) = checked("height_m", HEIGHT_RANGE, "height (m)")? {
        site.height_m = x;
    }
    site.gravity_m_s2 = checked("gravity_m_s2", GRAVITY_RANGE, "gravity (m/s²)")?;
    Ok(site)
}

#[cfg(test)]
mod tests {
    use crate::Config;

    /// The default with its `[site]` table replaced by `site`.
    fn with_site(site: &str) -> String {
        let default_site = "[site]\nlatitude_deg = 50.21\nheight_m = 180.0\n";
        assert_eq!(crate::DEFAULT_TOML.matches(default_site).count(), 1);
        crate::DEFAULT_TOML.replacen(default_site, &format!("{site}\n"), 1)
    }

    #[test]
    fn the_site_gives_the_gravity_and_survives_a_round_trip() {
        let default = Config::parse(crate::DEFAULT_TOML, "d.toml").unwrap();
        assert!((default.site.gravity_m_s2() - 9.81033).abs() < 1e-5);
        let equator = Config::parse(
            &with_site("[site]\nlatitude_deg = 0\nheight_m = 0"),
            "s.toml",
        )
        .unwrap();
        assert!((equator.site.gravity_m_s2() - 9.780_325_335_9).abs() < 1e-9);
        let measured =
            Config::parse(&with_site("[site]\ngravity_m_s2 = 9.8106"), "s.toml").unwrap();
        assert_eq!(measured.site.gravity_m_s2(), 9.8106);
        let again = Config::parse(&measured.to_toml(), "again.toml").unwrap();
        assert_eq!(again.site, measured.site);
    }

    #[test]
    fn bad_site_values_name_their_key() {
        let cases = [
            (
                "[site]\nlatitude_deg = 91",
                "site.latitude_deg = 91: latitude (degrees) must be within -90…90",
            ),
            (
                "[site]\nheight_m = 'x'",
                "site.height_m = 'x': expected a number",
            ),
            (
                "[site]\ngravity_m_s2 = 98.1",
                "site.gravity_m_s2 = 98.1: gravity (m/s²) must be within 9.7…9.9",
            ),
            (
                "[site]\ng = 9.8",
                "site.g = 9.8: unknown key in the [site] table",
            ),
        ];
        for (site, expected) in cases {
            let err = Config::parse(&with_site(site), "s.toml")
                .unwrap_err()
                .to_string();
            assert!(err.contains(expected), "{err}\n  expected {expected}");
        }
    }
}

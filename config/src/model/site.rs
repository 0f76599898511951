//! The site: where the robot is, for the one local gravity that the simulator and every
//! estimator use (WGS-84 normal gravity at its latitude and height, or a measured value).

use serde::Serialize;
use shmfusion_estimators::gravity::{
    normal_gravity, DEFAULT_SITE_HEIGHT_M, DEFAULT_SITE_LATITUDE_DEG,
};

/// The site.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Site {
    pub latitude_deg: f64,
    pub height_m: f64,
    /// A measured gravity, m/s², used instead of the normal gravity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
}

impl Default for Site {
    fn default() -> Self {
        Self {
            latitude_deg: DEFAULT_SITE_LATITUDE_DEG,
            height_m: DEFAULT_SITE_HEIGHT_M,
            gravity_m_s2: None,
        }
    }
}

impl Site {
    /// The local gravity, m/s².
    pub fn gravity_m_s2(&self) -> f64 {
        self.gravity_m_s2
            .unwrap_or_else(|| normal_gravity(self.latitude_deg, self.height_m))
    }
}

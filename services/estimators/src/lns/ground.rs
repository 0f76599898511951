//! The ground robot's LNS, beyond the dissertation: what a wheeled robot knows about its own
//! motion, on the error-state filter's strapdown core (`crate::error_state`, the one quaternion
//! mechanisation, Kalman update and stationarity detector of this crate).
//!
//! Why not the printed 21-state model: it carries the trajectory accelerations n as random
//! walks of their own, so a tilt error and an acceleration explain the accelerometer equally
//! well, nothing ever tells them apart, and the gyro error is never learnt; its speed and track
//! are integrals of the filtered n_y that no measurement bounds (38 m after a minute's drive,
//! 4.4 km and −63 m/s after 270 s standing still, on the simulator's MPU-6050). A ground robot
//! does know more:
//!
//! * it stops: at rest (detected from the IMU alone, the error-state filter's detector) its
//!   velocity is zero (ZUPT) and so is its body rate (ZARU, which learns the gyro bias on every
//!   axis), and the accelerometer reads gravity alone (gravity-aided tilt, which separates tilt
//!   from acceleration and learns the accelerometer bias);
//! * it does not slide: its body velocity has no lateral or vertical part (the non-holonomic
//!   constraint), which ties the track to the heading and the climb to the pitch;
//! * nothing observes its heading (no magnetometer or GNSS in the LNS: the dissertation's
//!   autonomous mode), so none of those updates may turn it (`Gain::level_only`): it is the
//!   bias-corrected gyro's;
//! * it has limits: a speed above `max_speed_m_s` or a tilt beyond `max_tilt_rad` is a
//!   divergence, which resets the filter and sets the status bit.

use crate::error_state::{DivergenceLimits, ErrorStateSettings, GroundConstraints};

/// What sets a ground robot's LNS apart from the general error-state filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundLnsSettings {
    /// Fastest the robot can go, m/s: beyond it the filter has diverged.
    pub max_speed_m_s: f64,
    /// Steepest roll or pitch the robot can stand, rad: beyond it the filter has diverged.
    pub max_tilt_rad: f64,
    pub constraints: GroundConstraints,
}

impl Default for GroundLnsSettings {
    fn default() -> Self {
        Self {
            // A small robot (the dissertation's "low speed", L6188): 4 m/s cruising with margin.
            max_speed_m_s: 10.0,
            max_tilt_rad: 60f64.to_radians(),
            constraints: GroundConstraints::default(),
        }
    }
}

impl GroundLnsSettings {
    /// The error-state settings of this LNS, from the filter's `base` (noise figures, gravity).
    pub fn filter_settings(&self, base: ErrorStateSettings) -> ErrorStateSettings {
        ErrorStateSettings {
            ground: Some(self.constraints),
            divergence: DivergenceLimits {
                max_speed_m_s: self.max_speed_m_s,
                max_tilt_rad: self.max_tilt_rad,
                ..base.divergence
            },
            ..base
        }
    }
}

//! Gravity-vector Kalman attitude filter, dissertation §5.4.4 (L5126–5160; digest fusion-lns.md §3).
//!
//! The state is the specific force of gravity in body axes, f (at rest and level f = (0, 0, +g)
//! in FLU). Between samples it turns against the body rate Ω (L5130):
//!
//! `f_i = T0·(f_{i−1} × Ω_{i−1}) + f_{i−1}`, i.e. `A_i = I − T0·[Ω]×`
//!
//! (the text writes it for g = −f; the recursion is the same). The accelerometer triad measures f
//! directly (C = I) with the robot's own acceleration treated as measurement noise: a small
//! steady-state gain (R ≫ Q, L5142) is what rejects it. The text gives no Q, R or attitude
//! formulas: Q is the gyro's angle random walk acting on |f|, R the accelerometer's noise plus the
//! expected motion acceleration, and roll and pitch come from the direction of f as in
//! [`tilt_from_specific_force`] (the text's `β = asin(a_y/g)`, L5747, in its axes; with the
//! dissertation's y forward, x right: β = −θ, χ = φ).
//!
//! The cross product is frame-independent, so the filter runs in FLU. Yaw is not observable from
//! gravity; it is the integrated Euler yaw rate, reported for completeness.

use nalgebra::{Matrix3, Vector3};

use crate::attitude::{euler_rates, tilt_from_specific_force, wrap_pi};
use crate::kalman::{self, FilterStatus, CHI2_999};
use crate::plausibility::ImuLimits;
use crate::rejected::{self, Rejected};

/// Settings of [`GravityKf`]. Defaults: MPU-6050 gyro noise (the seed's Allan figure,
/// 0.009145 °/s/√Hz) and a ground robot's motion acceleration (0.5 m/s² RMS) as accelerometer
/// noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityKfSettings {
    /// Gyro angle random walk, rad/√s.
    pub gyro_arw_rad_sqrt_s: f64,
    /// Accelerometer noise plus unmodelled motion acceleration, m/s² (one sigma per axis).
    pub accel_noise_m_s2: f64,
    /// Initial standard deviation of f, m/s².
    pub initial_sigma_m_s2: f64,
    /// Longest step that is propagated; longer gaps reset the filter, s.
    pub max_step_s: f64,
    /// Innovation gate (χ², 3 degrees of freedom).
    pub gate: f64,
    /// Gate refusals in a row that count as divergence. Only refusals of a specific force
    /// within `max_gravity_deviation_m_s2` of g in size count (and a reading that is not
    /// refused breaks the run): such a reading looks like gravity, so a run of them says the
    /// state is wrong; any other is the body accelerating, which the gate is right to refuse.
    pub max_rejections_in_a_row: u32,
    /// Largest |‖f‖ − g| of a refused reading that counts towards divergence, m/s².
    pub max_gravity_deviation_m_s2: f64,
    pub limits: ImuLimits,
    /// Local gravity, m/s².
    pub gravity_m_s2: f64,
}

impl Default for GravityKfSettings {
    fn default() -> Self {
        Self {
            gyro_arw_rad_sqrt_s: 0.009145f64.to_radians(),
            accel_noise_m_s2: 0.5,
            initial_sigma_m_s2: 1.0,
            max_step_s: 0.5,
            gate: CHI2_999[3],
            max_rejections_in_a_row: 200,
            // 0.1 g: beyond the noise and vibration of a body at rest or cruising, below the
            // centripetal acceleration of a fast turn.
            max_gravity_deviation_m_s2: 0.1 * crate::STANDARD_GRAVITY,
            gravity_m_s2: crate::STANDARD_GRAVITY,
            limits: ImuLimits::default(),
        }
    }
}

#[derive(Debug, Clone)]
pub struct GravityKf {
    settings: GravityKfSettings,
    f: Vector3<f64>,
    p: Matrix3<f64>,
    yaw: f64,
    status: FilterStatus,
}

/// Largest variance of f before the filter counts as diverged, (m/s²)².
const MAX_VARIANCE: f64 = 1e4;

impl GravityKf {
    pub fn new(settings: GravityKfSettings) -> Self {
        Self {
            settings,
            f: Vector3::zeros(),
            p: Matrix3::identity() * settings.initial_sigma_m_s2.powi(2),
            yaw: 0.0,
            status: FilterStatus::default(),
        }
    }

    pub fn settings(&self) -> &GravityKfSettings {
        &self.settings
    }

    /// The estimated specific force of gravity, body FLU, m/s².
    pub fn state(&self) -> &Vector3<f64> {
        &self.f
    }

    pub fn covariance(&self) -> &Matrix3<f64> {
        &self.p
    }

    pub fn status(&self) -> FilterStatus {
        self.status
    }

    /// Roll and pitch (rad, FLU/Z-Y-X) from the estimated gravity direction, and the integrated
    /// yaw; `None` until initialised.
    pub fn euler(&self) -> Option<(f64, f64, f64)> {
        if !self.status.initialised {
            return None;
        }
        tilt_from_specific_force(&self.f).map(|(roll, pitch)| (roll, pitch, self.yaw))
    }

    /// Propagates over `dt_s` with the body rate `w` (rad/s, FLU). Before the first
    /// accelerometer sample there is nothing to propagate, and this does nothing.
    pub fn predict(&mut self, dt_s: f64, w: &Vector3<f64>) -> Result<(), Rejected> {
        rejected::bounded(
            "angular rate",
            w.iter(),
            self.settings.limits.max_angular_rate_rad_s,
        )?;
        if !self.status.initialised {
            return Ok(());
        }
        // A gap: start again from the next accelerometer sample.
        rejected::step_or_reset(dt_s, self.settings.max_step_s, || self.reset())?;
        let a = Matrix3::identity() - w.cross_matrix() * dt_s;
        // Gyro noise turns f by an angle of variance θ²·T0: |f|² of that, on every axis.
        let q = self.settings.gyro_arw_rad_sqrt_s.powi(2) * dt_s * self.f.norm_squared();
        let (roll, pitch) = tilt_from_specific_force(&self.f).unwrap_or((0.0, 0.0));
        self.yaw = wrap_pi(self.yaw + dt_s * euler_rates(roll, pitch, w).z);
        self.f = a * self.f;
        let mut p = a * self.p * a.transpose() + Matrix3::identity() * q;
        kalman::symmetrise(&mut p);
        self.p = p;
        self.check_divergence();
        Ok(())
    }

    /// Corrects with the accelerometer's specific force `f` (m/s², FLU). The first sample
    /// initialises the state. Returns the normalised innovation squared.
    pub fn update_accel(&mut self, f: &Vector3<f64>) -> Result<f64, Rejected> {
        rejected::bounded(
            "specific force",
            f.iter(),
            self.settings.limits.max_specific_force_m_s2,
        )?;
        if !self.status.initialised {
            if tilt_from_specific_force(f).is_none() {
                return Err(Rejected::Implausible {
                    what: "specific force without a direction",
                });
            }
            self.f = *f;
            self.p = Matrix3::identity() * self.settings.initial_sigma_m_s2.powi(2);
            self.status.initialised = true;
            self.status.accepted();
            return Ok(0.0);
        }
        let r = Matrix3::identity() * self.settings.accel_noise_m_s2.powi(2);
        let y = f - self.f;
        match kalman::update(
            &mut self.f,
            &mut self.p,
            &y,
            &Matrix3::identity(),
            &r,
            self.settings.gate,
            "accelerometer",
        ) {
            Ok(nis) => {
                self.status.accepted();
                Ok(nis)
            }
            Err(e) => {
                // Before this, a turntable spin on x-io's recording (0.8 g of centripetal
                // acceleration for 6 s) was taken for divergence every 2 s, and each reset
                // re-initialised the state from that acceleration: 15° of roll error.
                let looks_like_gravity = (f.norm() - self.settings.gravity_m_s2).abs()
                    <= self.settings.max_gravity_deviation_m_s2;
                if looks_like_gravity {
                    self.status.rejected();
                } else {
                    self.status.rejected_updates += 1;
                }
                self.check_divergence();
                Err(e)
            }
        }
    }

    fn check_divergence(&mut self) {
        let too_many = self.status.rejections_in_a_row > self.settings.max_rejections_in_a_row;
        if too_many
            || !self.f.iter().all(|v| v.is_finite())
            || !kalman::covariance_healthy(&self.p, MAX_VARIANCE)
        {
            self.reset();
        }
    }

    fn reset(&mut self) {
        self.status.diverged();
        self.p = Matrix3::identity() * self.settings.initial_sigma_m_s2.powi(2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_from_euler;

    // Digest fusion-lns.md §7, T16: g = (0, 0, 9.8106), Ω = (0.1, 0, 0), T0 = 0.01.
    #[test]
    fn t16_one_propagation_step() {
        let mut kf = GravityKf::new(GravityKfSettings::default());
        kf.update_accel(&Vector3::new(0.0, 0.0, 9.8106)).unwrap();
        kf.predict(0.01, &Vector3::new(0.1, 0.0, 0.0)).unwrap();
        assert!((kf.state() - Vector3::new(0.0, 0.0098106, 9.8106)).norm() < 1e-12);
    }

    #[test]
    fn tracks_tilt_through_rotation_and_rejects_motion_acceleration() {
        let g = 9.80665;
        let mut kf = GravityKf::new(GravityKfSettings::default());
        let dt = 0.01;
        let mut worst: f64 = 0.0;
        for i in 0..3000 {
            let t = i as f64 * dt;
            let (roll, pitch) = (0.3 * (0.4 * t).sin(), 0.2 * (0.25 * t).sin());
            let (droll, dpitch) = (0.12 * (0.4 * t).cos(), 0.05 * (0.25 * t).cos());
            let w = Vector3::new(droll, dpitch * roll.cos(), -dpitch * roll.sin());
            let f_true =
                quaternion_from_euler(roll, pitch, 0.0).inverse() * Vector3::new(0.0, 0.0, g);
            // A ±0.8 m/s² forward-backward motion disturbs the accelerometer.
            let motion = Vector3::new(0.8 * (1.3 * t).sin(), 0.0, 0.0);
            if i > 0 {
                kf.predict(dt, &w).unwrap();
            }
            let _ = kf.update_accel(&(f_true + motion));
            if t > 10.0 {
                let (r, p, _) = kf.euler().unwrap();
                worst = worst.max((r - roll).abs()).max((p - pitch).abs());
            }
        }
        // An accelerometer-only tilt would be off by up to asin(0.8/g) = 4.7°.
        assert!(worst.to_degrees() < 1.0, "worst {}°", worst.to_degrees());
        assert_eq!(kf.status().resets, 0);
    }

    #[test]
    fn bad_input_is_refused_and_a_gap_resets() {
        let mut kf = GravityKf::new(GravityKfSettings::default());
        let f = Vector3::new(0.0, 0.0, 9.8);
        kf.update_accel(&f).unwrap();
        let (x, p) = (*kf.state(), *kf.covariance());
        assert!(kf.update_accel(&Vector3::new(f64::NAN, 0.0, 9.8)).is_err());
        assert!(kf.update_accel(&Vector3::new(0.0, 0.0, 1e6)).is_err());
        assert!(kf
            .predict(0.01, &Vector3::new(0.0, f64::INFINITY, 0.0))
            .is_err());
        assert!(kf.predict(-0.01, &Vector3::zeros()).is_err());
        assert_eq!((*kf.state(), *kf.covariance()), (x, p));
        assert!(kf.status().initialised);
        assert!(kf.predict(5.0, &Vector3::zeros()).is_err());
        assert!(kf.status().reset && !kf.status().initialised);
        kf.update_accel(&f).unwrap();
        assert!(kf.status().initialised && !kf.status().reset);
    }

    #[test]
    fn persistent_disagreement_is_divergence() {
        let settings = GravityKfSettings {
            max_rejections_in_a_row: 5,
            ..Default::default()
        };
        let mut kf = GravityKf::new(settings);
        kf.update_accel(&Vector3::new(0.0, 0.0, 9.8)).unwrap();
        for _ in 0..300 {
            kf.predict(0.01, &Vector3::zeros()).unwrap();
        }
        // The accelerometer now says upside down: refused until the filter gives up and resets.
        let flipped = Vector3::new(0.0, 0.0, -9.8);
        for _ in 0..6 {
            assert!(kf.update_accel(&flipped).is_err());
        }
        assert!(kf.status().reset);
        kf.update_accel(&flipped).unwrap();
        assert_eq!(kf.state(), &flipped);
    }

    #[test]
    fn a_sustained_acceleration_is_refused_without_a_reset() {
        let settings = GravityKfSettings {
            max_rejections_in_a_row: 5,
            ..Default::default()
        };
        let mut kf = GravityKf::new(settings);
        let level = Vector3::new(0.0, 0.0, 9.8);
        kf.update_accel(&level).unwrap();
        for _ in 0..300 {
            kf.predict(0.01, &Vector3::zeros()).unwrap();
            kf.update_accel(&level).unwrap();
        }
        // A turntable's 0.8 g of centripetal acceleration, for far longer than five samples:
        // not gravity-sized, so the refusals are the body's acceleration, not divergence.
        let spinning = Vector3::new(0.8 * 9.8, 0.0, 9.8);
        for _ in 0..600 {
            kf.predict(0.01, &Vector3::zeros()).unwrap();
            assert!(kf.update_accel(&spinning).is_err());
        }
        assert_eq!(kf.status().resets, 0);
        let (roll, pitch, _) = kf.euler().unwrap();
        assert!(roll.abs() < 1e-3 && pitch.abs() < 1e-3, "{roll} {pitch}");
    }
}

//! The simulated wheel odometry of a differential-drive robot (dissertation §1.2.3): the body's
//! true forward speed and yaw rate split onto two wheels, turned by wheels whose true radii and
//! track differ from the nominal ones the driver converts with, slipping, and counted by
//! encoders in whole ticks.
//!
//! Each wheel's angle accumulates exactly (f64) and the encoder reports its floor in ticks, so
//! the quantisation error does not accumulate: over any interval the distance is right to one
//! tick. The conversion back to speeds is the one every odometry source uses
//! ([`shmfusion_formats::Wheels::sample`]).

use rand_chacha::ChaCha20Rng;
use shm_types::OdometrySample;
use shmfusion_formats::Wheels;

use crate::noise::normal;
use crate::truth::Truth;

/// What the robot's wheels and encoders are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometrySettings {
    /// The nominal geometry, which the counts are converted with.
    pub wheels: Wheels,
    /// One-sigma relative error of each wheel's true rolling radius against the nominal one
    /// (drawn once per seed, separately for each wheel: tyre wear, pressure, manufacturing).
    pub radius_error_sigma: f64,
    /// One-sigma relative error of the true track (the contact patches are not points).
    pub track_error_sigma: f64,
    /// Slip: white relative noise on each wheel's rim speed (one sigma, per sample).
    pub slip_sigma: f64,
}

/// One running pair of encoders.
#[derive(Debug, Clone)]
pub struct OdometrySim {
    settings: OdometrySettings,
    /// True rolling radii (left, right) and true track, m.
    radius_m: (f64, f64),
    track_m: f64,
    /// Wheel angles, in revolutions.
    turns: (f64, f64),
    previous: Option<(i64, i64)>,
    rng: ChaCha20Rng,
}

impl OdometrySim {
    pub fn new(settings: OdometrySettings, mut rng: ChaCha20Rng) -> Self {
        let w = settings.wheels;
        let mut draw = |sigma: f64, nominal: f64| nominal * (1.0 + sigma * normal(&mut rng));
        let radius_m = (
            draw(settings.radius_error_sigma, w.wheel_radius_m),
            draw(settings.radius_error_sigma, w.wheel_radius_m),
        );
        let track_m = draw(settings.track_error_sigma, w.track_m);
        Self {
            settings,
            radius_m,
            track_m,
            turns: (0.0, 0.0),
            previous: None,
            rng,
        }
    }

    pub fn settings(&self) -> &OdometrySettings {
        &self.settings
    }

    /// The counts at `truth`, `dt` seconds after the previous sample, over which the wheels
    /// turned at the truth's speeds.
    pub fn sample(&mut self, truth: &Truth, dt: f64) -> OdometrySample {
        let forward = (truth.attitude.inverse() * truth.velocity_m_s).x;
        let yaw_rate = truth.angular_rate_rad_s.z;
        let half = 0.5 * yaw_rate * self.track_m;
        let slip = self.settings.slip_sigma;
        let rim_left = (forward - half) * (1.0 + slip * normal(&mut self.rng));
        let rim_right = (forward + half) * (1.0 + slip * normal(&mut self.rng));
        let tau = std::f64::consts::TAU;
        if self.previous.is_some() {
            self.turns.0 += rim_left * dt / (tau * self.radius_m.0);
            self.turns.1 += rim_right * dt / (tau * self.radius_m.1);
        }
        let per_rev = self.settings.wheels.ticks_per_rev as f64;
        let counts = (
            (self.turns.0 * per_rev).floor() as i64,
            (self.turns.1 * per_rev).floor() as i64,
        );
        let sample = self.settings.wheels.sample(0, counts, self.previous, dt);
        self.previous = Some(counts);
        sample
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::Scenario;

    #[test]
    fn counts_follow_the_drive_and_the_turns() {
        let settings = crate::presets::encoders();
        let mut sim = OdometrySim::new(settings, stream(1, "odometry"));
        let trajectory = Scenario::Manoeuvre.trajectory(1);
        let (mut distance, mut heading, mut path) = (0.0, 0.0, 0.0);
        // What the wheels' heading must be without slip: each wheel's rim speed scaled by the
        // nominal over its true radius, their difference over the nominal track.
        let nominal = settings.wheels;
        let scale = (
            nominal.wheel_radius_m / sim.radius_m.0,
            nominal.wheel_radius_m / sim.radius_m.1,
        );
        let (mut expected_heading, mut slip_variance) = (0.0, 0.0);
        let dt = 0.02;
        for k in 0..(trajectory.cycle_s() / dt) as u64 {
            let truth = trajectory.truth(k as f64 * dt);
            let (forward, yaw_rate) = (
                (truth.attitude.inverse() * truth.velocity_m_s).x,
                truth.angular_rate_rad_s.z,
            );
            let half = 0.5 * yaw_rate * sim.track_m;
            if k > 0 {
                let (left, right) = ((forward - half) * scale.0, (forward + half) * scale.1);
                expected_heading += (right - left) / nominal.track_m * dt;
                let per_wheel = settings.slip_sigma * dt / nominal.track_m;
                slip_variance += per_wheel * per_wheel * (left * left + right * right);
            }
            let s = sim.sample(&truth, dt);
            distance += s.forward_speed_m_s * dt;
            heading += s.yaw_rate_rad_s * dt;
            path += truth.velocity_m_s.norm() * dt;
        }
        let end = trajectory.truth(trajectory.cycle_s() - dt);
        // The radius error (0.1 %), slip (0.5 %) and whole ticks keep the wheels' distance
        // within a per cent of the path.
        assert!(path > 10.0, "{path}");
        assert!(
            (distance - path).abs() < 0.01 * path,
            "{distance} m against {path} m"
        );
        // The heading drifts from the net turn by what the radius and track errors make it
        // (odometry's systematic error); slip adds a random walk (bounded here at 4 sigma) and
        // whole ticks at most one count per wheel.
        let net = end.euler_rad.z;
        let tick_m = std::f64::consts::TAU * nominal.wheel_radius_m / nominal.ticks_per_rev as f64;
        let bound = 4.0 * slip_variance.sqrt() + 2.0 * tick_m / nominal.track_m;
        assert!(
            (heading - expected_heading).abs() < bound,
            "{heading} against {expected_heading} ± {bound} (net turn {net})"
        );
        assert!(
            (heading - net).abs() > 1e-4,
            "the radius and track errors left no trace"
        );
    }
}

//! Trajectories with ground truth, in closed form.
//!
//! A trajectory is a list of [`Segment`]s of a ground robot's path, each with a constant forward
//! acceleration and a constant yaw rate, so position, velocity and acceleration follow
//! analytically (the integral of `(v0 + a·s)·e^{i(ψ0 + ω·s)}` has a closed form). On top of the
//! path, each segment may tilt or swivel the body by a smooth excursion `A·(1 − cos 2πu/T)/2`
//! (zero with zero rate at both ends), and a [`Vibration`] adds sinusoidal base oscillation.
//!
//! Everything is analytic and kinematically consistent: the body rate comes from the Euler
//! rates through the Z-Y-X kinematics, the specific force is `Rᵀ(a_nav − g_nav)`.

use std::f64::consts::TAU;

use nalgebra::{Complex, UnitQuaternion, Vector3};

use crate::environment::default_gravity;
use crate::handheld::Handheld;
use crate::truth::Truth;

/// One piece of the path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Segment {
    pub duration_s: f64,
    /// Forward acceleration along the path, m/s².
    pub accel_m_s2: f64,
    /// Rate of turn of the path (and the body), rad/s; positive turns left.
    pub yaw_rate_rad_s: f64,
    /// Peak of a smooth roll / pitch / yaw excursion of the body over the segment, rad.
    pub roll_peak_rad: f64,
    pub pitch_peak_rad: f64,
    pub yaw_peak_rad: f64,
}

/// Sinusoidal base oscillation: `A·sin(2πf·t + φ)` on each Euler angle and on height.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vibration {
    /// Roll, pitch, yaw amplitudes, rad.
    pub angle_amplitude_rad: [f64; 3],
    /// Roll, pitch, yaw phases, rad.
    pub angle_phase_rad: [f64; 3],
    /// Frequency of the angular oscillation, Hz.
    pub angle_frequency_hz: f64,
    /// Vertical amplitude, m.
    pub height_amplitude_m: f64,
    /// Frequency of the vertical oscillation, Hz.
    pub height_frequency_hz: f64,
}

/// Why a list of segments is not a trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("segment {index}: duration_s = {value} must be a positive number of seconds")]
    Duration { index: usize, value: f64 },
    #[error("segment {index}: a value is not finite")]
    NotFinite { index: usize },
    #[error("a trajectory needs at least one segment")]
    Empty,
    #[error("a repeating trajectory must end at its start speed (ends at {end_m_s} m/s)")]
    RepeatSpeed { end_m_s: f64 },
    #[error("a vibration value is not finite or a frequency is negative")]
    BadVibration,
}

/// The path state where a segment starts, relative to the start of a cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Start {
    t_s: f64,
    /// East + i·north, m.
    position: Complex<f64>,
    yaw_rad: f64,
    speed_m_s: f64,
}

/// Path state at one instant: position, velocity, acceleration (east + i·north) and yaw, yaw rate.
struct PathState {
    position: Complex<f64>,
    velocity: Complex<f64>,
    acceleration: Complex<f64>,
    yaw: f64,
    yaw_rate: f64,
}

/// A closed-form trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    segments: Vec<Segment>,
    starts: Vec<Start>,
    /// State at the end of the last segment (one cycle).
    end: Start,
    repeat: bool,
    vibration: Vibration,
    /// Handheld swings and bursts on top of the path.
    handheld: Option<Handheld>,
    /// Local gravity, m/s²: the specific force is `Rᵀ(a + (0, 0, g))`.
    gravity_m_s2: f64,
}

impl Trajectory {
    /// The trajectory from `segments`, starting at rest at the origin heading `initial_yaw_rad`
    /// (0 = east). With `repeat` the segments run again and again (each cycle starting where the
    /// last ended, turned by the cycle's net yaw); without, the body cruises on at its final speed.
    pub fn new(
        segments: Vec<Segment>,
        initial_yaw_rad: f64,
        repeat: bool,
        vibration: Vibration,
    ) -> Result<Self, TrajectoryError> {
        if segments.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        let v = &vibration;
        let vib_values = v
            .angle_amplitude_rad
            .iter()
            .chain(&v.angle_phase_rad)
            .chain([
                &v.angle_frequency_hz,
                &v.height_amplitude_m,
                &v.height_frequency_hz,
            ]);
        if vib_values.clone().any(|x| !x.is_finite())
            || v.angle_frequency_hz < 0.0
            || v.height_frequency_hz < 0.0
        {
            return Err(TrajectoryError::BadVibration);
        }
        let mut starts = Vec::with_capacity(segments.len());
        let mut start = Start {
            t_s: 0.0,
            position: Complex::new(0.0, 0.0),
            yaw_rad: initial_yaw_rad,
            speed_m_s: 0.0,
        };
        for (index, s) in segments.iter().enumerate() {
            let values = [
                s.duration_s,
                s.accel_m_s2,
                s.yaw_rate_rad_s,
                s.roll_peak_rad,
                s.pitch_peak_rad,
                s.yaw_peak_rad,
            ];
            if values.iter().any(|x| !x.is_finite()) {
                return Err(TrajectoryError::NotFinite { index });
            }
            if s.duration_s <= 0.0 {
                return Err(TrajectoryError::Duration {
                    index,
                    value: s.duration_s,
                });
            }
            starts.push(start);
            let at_end = path_in_segment(&start, s, s.duration_s);
            start = Start {
                t_s: start.t_s + s.duration_s,
                position: at_end.position,
                yaw_rad: at_end.yaw,
                speed_m_s: start.speed_m_s + s.accel_m_s2 * s.duration_s,
            };
        }
        if repeat && start.speed_m_s.abs() > 1e-9 {
            return Err(TrajectoryError::RepeatSpeed {
                end_m_s: start.speed_m_s,
            });
        }
        Ok(Self {
            segments,
            starts,
            end: start,
            repeat,
            vibration,
            handheld: None,
            gravity_m_s2: default_gravity(),
        })
    }

    /// This trajectory under local gravity `gravity_m_s2` (the configuration's site).
    pub fn with_gravity(mut self, gravity_m_s2: f64) -> Self {
        self.gravity_m_s2 = gravity_m_s2;
        self
    }

    /// The local gravity the specific force is computed with, m/s².
    pub fn gravity_m_s2(&self) -> f64 {
        self.gravity_m_s2
    }

    /// This trajectory with `handheld`'s swings and bursts added to it.
    pub fn with_handheld(mut self, handheld: Handheld) -> Self {
        self.handheld = Some(handheld);
        self
    }

    /// Length of one pass through the segments, s.
    pub fn cycle_s(&self) -> f64 {
        self.end.t_s
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The truth at `t_s` seconds after the motion epoch; before it the body rests at the start.
    pub fn truth(&self, t_s: f64) -> Truth {
        let (path, excursion) = self.path(t_s.max(0.0));
        let vib = &self.vibration;
        let mut euler = Vector3::new(0.0, 0.0, path.yaw);
        let mut euler_rates = Vector3::new(0.0, 0.0, path.yaw_rate);
        euler += excursion.0;
        euler_rates += excursion.1;
        let w = TAU * vib.angle_frequency_hz;
        for axis in 0..3 {
            let phase = w * t_s + vib.angle_phase_rad[axis];
            euler[axis] += vib.angle_amplitude_rad[axis] * phase.sin();
            euler_rates[axis] += vib.angle_amplitude_rad[axis] * w * phase.cos();
        }
        let wh = TAU * vib.height_frequency_hz;
        let a_h = vib.height_amplitude_m;
        let position = Vector3::new(path.position.re, path.position.im, a_h * (wh * t_s).sin());
        let velocity = Vector3::new(
            path.velocity.re,
            path.velocity.im,
            a_h * wh * (wh * t_s).cos(),
        );
        let acceleration = Vector3::new(
            path.acceleration.re,
            path.acceleration.im,
            -a_h * wh * wh * (wh * t_s).sin(),
        );
        let (mut position, mut velocity, mut acceleration) = (position, velocity, acceleration);
        if let Some(handheld) = &self.handheld {
            let h = handheld.state(t_s);
            euler += h.euler;
            euler_rates += h.euler_rates;
            position += h.position;
            velocity += h.velocity;
            acceleration += h.acceleration;
        }
        let attitude = UnitQuaternion::from_euler_angles(euler.x, euler.y, euler.z);
        let specific_force =
            attitude.inverse() * (acceleration + Vector3::new(0.0, 0.0, self.gravity_m_s2));
        Truth {
            t_s,
            attitude,
            euler_rad: euler,
            angular_rate_rad_s: body_rate(&euler, &euler_rates),
            specific_force_m_s2: specific_force,
            acceleration_m_s2: acceleration,
            velocity_m_s: velocity,
            position_m: position,
        }
    }

    /// Path state and the (angles, rates) of the segment's excursion at `t_s` ≥ 0.
    fn path(&self, t_s: f64) -> (PathState, (Vector3<f64>, Vector3<f64>)) {
        let cycle_s = self.cycle_s();
        let no_excursion = (Vector3::zeros(), Vector3::zeros());
        if t_s >= cycle_s && !self.repeat {
            let cruise = Segment {
                duration_s: f64::INFINITY,
                ..Default::default()
            };
            return (
                path_in_segment(&self.end, &cruise, t_s - cycle_s),
                no_excursion,
            );
        }
        // Cycle k starts where cycle k−1 ended: turned by k·Δψ, displaced by the sum of the
        // turned displacements ΔP·Σ e^{ijΔψ}.
        let k = (t_s / cycle_s).floor();
        let u = t_s - k * cycle_s;
        let index = self
            .starts
            .partition_point(|s| s.t_s <= u)
            .saturating_sub(1);
        let start = &self.starts[index];
        let segment = &self.segments[index];
        let local = u - start.t_s;
        let mut state = path_in_segment(start, segment, local);
        if k > 0.0 {
            let initial_yaw = self.starts[0].yaw_rad;
            let turn = self.end.yaw_rad - initial_yaw;
            let rotation = Complex::from_polar(1.0, k * turn);
            let displacement = self.end.position;
            let offset = if turn.abs() < 1e-12 {
                displacement * k
            } else {
                displacement * (Complex::new(1.0, 0.0) - rotation)
                    / (Complex::new(1.0, 0.0) - Complex::from_polar(1.0, turn))
            };
            state.position = offset + rotation * state.position;
            state.velocity *= rotation;
            state.acceleration *= rotation;
            state.yaw += k * turn;
        }
        (state, excursion(segment, local))
    }
}

/// The path `u` seconds into segment `s` that starts at `start`.
fn path_in_segment(start: &Start, s: &Segment, u: f64) -> PathState {
    let (v0, a, w, psi0) = (
        start.speed_m_s,
        s.accel_m_s2,
        s.yaw_rate_rad_s,
        start.yaw_rad,
    );
    let speed = v0 + a * u;
    let yaw = psi0 + w * u;
    let heading = Complex::from_polar(1.0, yaw);
    let heading0 = Complex::from_polar(1.0, psi0);
    let travelled = if w.abs() < 1e-12 {
        heading0 * (v0 * u + 0.5 * a * u * u)
    } else {
        // ∫₀ᵘ (v0 + a s) e^{i(ψ0 + ω s)} ds
        let i_w = Complex::new(0.0, w);
        (heading * speed - heading0 * v0) / i_w + (heading - heading0) * (a / (w * w))
    };
    PathState {
        position: start.position + travelled,
        velocity: heading * speed,
        acceleration: heading * a + heading * Complex::new(0.0, speed * w),
        yaw,
        yaw_rate: w,
    }
}

/// The smooth excursion `A(1 − cos 2πu/T)/2` of each angle, and its rate.
fn excursion(s: &Segment, u: f64) -> (Vector3<f64>, Vector3<f64>) {
    let w = TAU / s.duration_s;
    let shape = (1.0 - (w * u).cos()) / 2.0;
    let rate = w * (w * u).sin() / 2.0;
    let peaks = Vector3::new(s.roll_peak_rad, s.pitch_peak_rad, s.yaw_peak_rad);
    (peaks * shape, peaks * rate)
}

/// Body angular rate (FLU) from Z-Y-X Euler angles and their rates.
pub fn body_rate(euler: &Vector3<f64>, rates: &Vector3<f64>) -> Vector3<f64> {
    let (r, p) = (euler.x, euler.y);
    let (dr, dp, dy) = (rates.x, rates.y, rates.z);
    Vector3::new(
        dr - dy * p.sin(),
        dp * r.cos() + dy * r.sin() * p.cos(),
        -dp * r.sin() + dy * r.cos() * p.cos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Velocity and acceleration are the derivatives of position; the body rate matches the
    /// attitude's change; the specific force is Rᵀ(a − g).
    #[test]
    fn every_scenario_is_kinematically_consistent() {
        let h = 1e-5;
        for scenario in Scenario::all() {
            let trajectory = scenario.trajectory(1);
            for i in 0..600 {
                let t = 0.0137 + i as f64 * 0.173;
                let (a, b, c) = (
                    trajectory.truth(t - h),
                    trajectory.truth(t),
                    trajectory.truth(t + h),
                );
                let dv = (c.position_m - a.position_m) / (2.0 * h);
                assert!(
                    (dv - b.velocity_m_s).norm() < 1e-4,
                    "{scenario:?} t={t}: {dv} vs {}",
                    b.velocity_m_s
                );
                let da = (c.velocity_m_s - a.velocity_m_s) / (2.0 * h);
                assert!(
                    (da - b.acceleration_m_s2).norm() < 1e-3,
                    "{scenario:?} t={t}"
                );
                // q(t+h) ≈ q(t)·exp(ω h): the body rate from the attitude's change.
                let dq = b.attitude.inverse() * c.attitude;
                let omega = dq.scaled_axis() / h;
                assert!(
                    (omega - b.angular_rate_rad_s).norm() < 1e-3,
                    "{scenario:?} t={t}: {omega} vs {}",
                    b.angular_rate_rad_s
                );
                let f = b.attitude.inverse()
                    * (b.acceleration_m_s2 + Vector3::new(0.0, 0.0, default_gravity()));
                assert!((f - b.specific_force_m_s2).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn a_straight_run_accelerates_cruises_and_brakes_to_rest() {
        let segments = vec![
            Segment {
                duration_s: 2.0,
                accel_m_s2: 1.0,
                ..Default::default()
            },
            Segment {
                duration_s: 3.0,
                ..Default::default()
            },
            Segment {
                duration_s: 2.0,
                accel_m_s2: -1.0,
                ..Default::default()
            },
        ];
        let t = Trajectory::new(segments, 0.0, false, Vibration::default()).unwrap();
        assert!((t.truth(1.0).velocity_m_s.x - 1.0).abs() < 1e-12);
        assert!((t.truth(3.0).velocity_m_s.x - 2.0).abs() < 1e-12);
        let end = t.truth(7.0);
        assert!(end.velocity_m_s.norm() < 1e-12);
        // 2 m accelerating, 6 m cruising, 2 m braking.
        assert!((end.position_m.x - 10.0).abs() < 1e-9, "{}", end.position_m);
        assert!((t.truth(100.0).position_m - end.position_m).norm() < 1e-9);
        // At rest and level the accelerometer reads +g up; braking reads backwards.
        assert!(
            (t.truth(6.0).specific_force_m_s2 - Vector3::new(-1.0, 0.0, default_gravity())).norm()
                < 1e-12
        );
    }

    #[test]
    fn a_full_circle_returns_to_its_start_and_feels_the_centripetal_force() {
        let w = TAU / 10.0;
        let segments = vec![
            Segment {
                duration_s: 2.0,
                accel_m_s2: 1.0,
                ..Default::default()
            },
            Segment {
                duration_s: 10.0,
                yaw_rate_rad_s: w,
                ..Default::default()
            },
            Segment {
                duration_s: 2.0,
                accel_m_s2: -1.0,
                ..Default::default()
            },
        ];
        let t = Trajectory::new(segments, 0.3, true, Vibration::default()).unwrap();
        let (before, after) = (t.truth(2.0), t.truth(12.0));
        assert!((before.position_m - after.position_m).norm() < 1e-9);
        // Speed 2 m/s on a circle: a_c = v·ω toward the left (body +y).
        let mid = t.truth(7.0);
        assert!((mid.specific_force_m_s2.y - 2.0 * w).abs() < 1e-9);
        // Repeating: the second cycle starts where the first ended.
        let end = t.truth(t.cycle_s() - 1e-9);
        let next = t.truth(t.cycle_s() + 1e-9);
        assert!((end.position_m - next.position_m).norm() < 1e-6);
    }

    #[test]
    fn bad_segments_are_refused() {
        let zero = vec![Segment::default()];
        assert_eq!(
            Trajectory::new(zero, 0.0, false, Vibration::default()),
            Err(TrajectoryError::Duration {
                index: 0,
                value: 0.0
            })
        );
        let moving = vec![Segment {
            duration_s: 1.0,
            accel_m_s2: 1.0,
            ..Default::default()
        }];
        assert!(matches!(
            Trajectory::new(moving, 0.0, true, Vibration::default()),
            Err(TrajectoryError::RepeatSpeed { .. })
        ));
        assert_eq!(
            Trajectory::new(vec![], 0.0, false, Vibration::default()),
            Err(TrajectoryError::Empty)
        );
    }
}

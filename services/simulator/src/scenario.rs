//! The built-in scenarios. Each starts with the body at rest (so filters can initialise and the
//! gyro bias can be seen) and repeats forever, so a pipeline can run as long as it is left on.

use std::f64::consts::PI;

use crate::handheld::Handheld;
use crate::trajectory::{Segment, Trajectory, Vibration};

/// A built-in trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scenario {
    /// At rest and level, facing east: the Allan-variance record.
    Static,
    /// At rest, then roll, pitch and yaw excursions in place (30°, 20°, 90°): what the fusion
    /// daemon's attitude estimate is checked against. The pipeline's default.
    Tilt,
    /// Accelerate at 1 m/s² to 4 m/s, cruise 10 s, brake to rest, pause.
    Straight,
    /// A drive with turns and S-curves at 2 m/s, back to rest.
    Manoeuvre,
    /// At rest on an oscillating base: the three angles swing 0.1 rad at 1 rad/s, phases 0°,
    /// 45°, 90° (the base oscillation of the dissertation's drift study, appendix Ц), plus 1 mm
    /// of vertical motion at 5 Hz.
    Vibration,
    /// A device turned about in the hand: random roll, pitch and yaw swings (±35°, ±25°, ±150°
    /// at 0.03–0.25 Hz) drawn from the seed, about a fixed point.
    Handheld,
    /// The handheld swings with bursts of linear acceleration (0.2–0.4 g, 0.5–2 s, one every
    /// 6 s) in random directions.
    HandheldBursts,
}

impl Scenario {
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Static => "static",
            Scenario::Tilt => "tilt",
            Scenario::Straight => "straight",
            Scenario::Manoeuvre => "manoeuvre",
            Scenario::Vibration => "vibration",
            Scenario::Handheld => "handheld",
            Scenario::HandheldBursts => "handheld-bursts",
        }
    }

    pub fn all() -> [Scenario; 7] {
        [
            Scenario::Static,
            Scenario::Tilt,
            Scenario::Straight,
            Scenario::Manoeuvre,
            Scenario::Vibration,
            Scenario::Handheld,
            Scenario::HandheldBursts,
        ]
    }

    pub fn from_name(name: &str) -> Option<Scenario> {
        Scenario::all().into_iter().find(|s| s.name() == name)
    }

    /// Every name, for error messages.
    pub fn names() -> Vec<&'static str> {
        Scenario::all().iter().map(|s| s.name()).collect()
    }

    /// The trajectory; `seed` draws the motion of the random scenarios (handheld) and is
    /// ignored by the others.
    pub fn trajectory(self, seed: u64) -> Trajectory {
        let rest = |duration_s| Segment {
            duration_s,
            ..Default::default()
        };
        let drive = |duration_s, accel_m_s2, yaw_rate_deg_s: f64| Segment {
            duration_s,
            accel_m_s2,
            yaw_rate_rad_s: yaw_rate_deg_s.to_radians(),
            ..Default::default()
        };
        let deg = |x: f64| x * PI / 180.0;
        let mut vibration = Vibration::default();
        let segments = match self {
            Scenario::Static => vec![rest(60.0)],
            Scenario::Tilt => vec![
                rest(2.0),
                Segment {
                    duration_s: 6.0,
                    roll_peak_rad: deg(30.0),
                    ..Default::default()
                },
                Segment {
                    duration_s: 6.0,
                    pitch_peak_rad: deg(20.0),
                    ..Default::default()
                },
                Segment {
                    duration_s: 6.0,
                    yaw_peak_rad: deg(90.0),
                    ..Default::default()
                },
            ],
            Scenario::Straight => vec![
                rest(5.0),
                drive(4.0, 1.0, 0.0),
                drive(10.0, 0.0, 0.0),
                drive(4.0, -1.0, 0.0),
                rest(5.0),
            ],
            Scenario::Manoeuvre => vec![
                rest(5.0),
                drive(4.0, 0.5, 0.0),
                drive(3.0, 0.0, 0.0),
                // a left turn of 90°
                drive(5.0, 0.0, 18.0),
                drive(3.0, 0.0, 0.0),
                // an S-curve: 45° right, 90° left, 45° right
                drive(2.5, 0.0, -18.0),
                drive(5.0, 0.0, 18.0),
                drive(2.5, 0.0, -18.0),
                drive(3.0, 0.0, 0.0),
                // a right turn of 180° while slowing, then stop
                drive(10.0, -0.1, -18.0),
                drive(2.0, -0.5, 0.0),
                rest(5.0),
            ],
            Scenario::Vibration => {
                vibration = Vibration {
                    angle_amplitude_rad: [0.1; 3],
                    angle_phase_rad: [0.0, PI / 4.0, PI / 2.0],
                    angle_frequency_hz: 1.0 / (2.0 * PI),
                    height_amplitude_m: 0.001,
                    height_frequency_hz: 5.0,
                };
                vec![rest(60.0)]
            }
            Scenario::Handheld | Scenario::HandheldBursts => vec![rest(60.0)],
        };
        let trajectory =
            Trajectory::new(segments, 0.0, true, vibration).expect("built-in scenarios are valid");
        match self {
            Scenario::Handheld => trajectory.with_handheld(Handheld::random(seed, false)),
            Scenario::HandheldBursts => trajectory.with_handheld(Handheld::random(seed, true)),
            _ => trajectory,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_every_scenario_starts_at_rest() {
        for s in Scenario::all() {
            assert_eq!(Scenario::from_name(s.name()), Some(s));
            if s != Scenario::Vibration {
                // (the handheld ones rest for their first 3 s)
                let t = s.trajectory(1).truth(1.0);
                assert!(t.angular_rate_rad_s.norm() < 1e-12 && t.velocity_m_s.norm() < 1e-12);
            }
        }
    }

    #[test]
    fn the_manoeuvre_turns_and_stops() {
        let t = Scenario::Manoeuvre.trajectory(1);
        let end = t.truth(t.cycle_s() - 1.0);
        assert!(end.velocity_m_s.norm() < 1e-9, "{}", end.velocity_m_s);
        // 90° left, S-curve net 0, 180° right: net −90°.
        assert!(
            (end.euler_rad.z + PI / 2.0).abs() < 1e-9,
            "{}",
            end.euler_rad.z
        );
        assert!(t.truth(20.0).angular_rate_rad_s.z.abs() > 0.3);
    }
}

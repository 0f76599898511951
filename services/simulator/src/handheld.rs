//! Handheld-style motion: a device turned about in the hand, drawn at random from a seed.
//!
//! Each Euler angle is a sum of sinusoids whose frequencies lie in 0.03–0.25 Hz and whose
//! amplitudes add up to at most ±35° of roll, ±25° of pitch and ±150° of yaw; the amplitudes are
//! trimmed so that the sum of the three Euler rates stays within [`MAX_RATE_SUM_RAD_S`], inside an
//! MPU-6050's ±250 °/s. The swings fade in over [`RAMP_S`] after [`REST_S`] at rest, so filters
//! start from a still device. With bursts, the device is also moved: in every
//! [`BURST_SLOT_S`]-second slot one burst of linear acceleration of 0.2–0.4 g peak, in a random
//! direction, lasting 0.5–2 s, shaped `A·sin(2πu/T)` so that it starts and ends at rest.
//!
//! Everything is closed-form: angles, rates, acceleration, velocity and position follow
//! analytically, so the truth is exact at any instant.

use std::f64::consts::TAU;

use nalgebra::Vector3;
use rand::RngExt;

use crate::rng::stream;

/// Largest swing of roll, pitch and yaw, rad.
pub const SWING_LIMITS_RAD: [f64; 3] = [
    35.0 * std::f64::consts::PI / 180.0,
    25.0 * std::f64::consts::PI / 180.0,
    150.0 * std::f64::consts::PI / 180.0,
];
/// Band of the swings' frequencies, Hz.
pub const SWING_BAND_HZ: (f64, f64) = (0.03, 0.25);
/// Bound of |roll rate| + |pitch rate| + |yaw rate|, rad/s (230 °/s: no body axis reaches the
/// MPU-6050's 250 °/s range).
pub const MAX_RATE_SUM_RAD_S: f64 = 230.0 * std::f64::consts::PI / 180.0;
/// Time at rest before the swings start, s.
pub const REST_S: f64 = 3.0;
/// Time over which the swings fade in, s.
pub const RAMP_S: f64 = 5.0;
/// One burst of linear acceleration per slot of this length, s.
pub const BURST_SLOT_S: f64 = 6.0;
/// Peak of a burst, in units of g (9.80665 m/s²).
pub const BURST_PEAK_G: (f64, f64) = (0.2, 0.4);
/// Length of a burst, s.
pub const BURST_DURATION_S: (f64, f64) = (0.5, 2.0);
/// Sinusoids per angle.
const SWINGS_PER_AXIS: usize = 3;
/// The g of [`BURST_PEAK_G`].
const G0: f64 = 9.80665;

/// One sinusoid `A·sin(2πf·t + φ)` of an angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Swing {
    pub amplitude_rad: f64,
    pub frequency_hz: f64,
    pub phase_rad: f64,
}

/// A handheld motion drawn from a seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Handheld {
    seed: u64,
    /// Swings of roll, pitch and yaw.
    swings: [Vec<Swing>; 3],
    bursts: bool,
}

/// Angles (Z-Y-X, rad) and their rates, and the translation (ENU position, velocity,
/// acceleration) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandheldState {
    pub euler: Vector3<f64>,
    pub euler_rates: Vector3<f64>,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
}

/// A burst: start and length, s, and peak acceleration, ENU m/s².
#[derive(Debug, Clone, Copy, PartialEq)]
struct Burst {
    start_s: f64,
    duration_s: f64,
    peak: Vector3<f64>,
}

impl Handheld {
    /// The motion of `seed`; with `bursts`, linear-acceleration bursts on top of the swings.
    pub fn random(seed: u64, bursts: bool) -> Self {
        let mut rng = stream(seed, "handheld/swings");
        let (low, high) = SWING_BAND_HZ;
        let mut swings: [Vec<Swing>; 3] = std::array::from_fn(|axis| {
            // Random shares of the axis's limit, the whole reaching 60–100 % of it.
            let shares: Vec<f64> = (0..SWINGS_PER_AXIS)
                .map(|_| rng.random_range(0.2..1.0))
                .collect();
            let reach = rng.random_range(0.6..1.0) * SWING_LIMITS_RAD[axis];
            let total: f64 = shares.iter().sum();
            shares
                .iter()
                .map(|share| Swing {
                    amplitude_rad: reach * share / total,
                    // Log-uniform over the band: as many slow swings as fast ones.
                    frequency_hz: low * (high / low).powf(rng.random_range(0.0..1.0)),
                    phase_rad: rng.random_range(0.0..TAU),
                })
                .collect()
        });
        let peak_rate = |s: &[Swing]| -> f64 {
            s.iter()
                .map(|w| w.amplitude_rad * TAU * w.frequency_hz)
                .sum()
        };
        // The envelope's own rate adds at most a few per cent during the fade-in.
        let sum: f64 = swings.iter().map(|s| peak_rate(s)).sum::<f64>() * 1.05;
        if sum > MAX_RATE_SUM_RAD_S {
            // Trim yaw, the largest, first; then all alike if that is not enough.
            let others = (peak_rate(&swings[0]) + peak_rate(&swings[1])) * 1.05;
            let yaw = peak_rate(&swings[2]) * 1.05;
            let yaw_room = (MAX_RATE_SUM_RAD_S - others).max(0.5 * yaw.min(MAX_RATE_SUM_RAD_S));
            let yaw_scale = (yaw_room / yaw).min(1.0);
            swings[2]
                .iter_mut()
                .for_each(|w| w.amplitude_rad *= yaw_scale);
            let total = others + yaw * yaw_scale;
            if total > MAX_RATE_SUM_RAD_S {
                let scale = MAX_RATE_SUM_RAD_S / total;
                swings
                    .iter_mut()
                    .flatten()
                    .for_each(|w| w.amplitude_rad *= scale);
            }
        }
        Self {
            seed,
            swings,
            bursts,
        }
    }

    pub fn swings(&self) -> &[Vec<Swing>; 3] {
        &self.swings
    }

    pub fn has_bursts(&self) -> bool {
        self.bursts
    }

    /// The motion at `t_s` seconds after the motion epoch (at rest before it).
    pub fn state(&self, t_s: f64) -> HandheldState {
        let (envelope, envelope_rate) = envelope(t_s);
        let mut euler = Vector3::zeros();
        let mut euler_rates = Vector3::zeros();
        for (axis, swings) in self.swings.iter().enumerate() {
            let (mut angle, mut rate) = (0.0, 0.0);
            for w in swings {
                let omega = TAU * w.frequency_hz;
                let phase = omega * t_s + w.phase_rad;
                angle += w.amplitude_rad * phase.sin();
                rate += w.amplitude_rad * omega * phase.cos();
            }
            euler[axis] = envelope * angle;
            euler_rates[axis] = envelope_rate * angle + envelope * rate;
        }
        let (position, velocity, acceleration) = self.translation(t_s);
        HandheldState {
            euler,
            euler_rates,
            position,
            velocity,
            acceleration,
        }
    }

    /// The burst of slot `index` (slots start after the fade-in).
    fn burst(&self, index: u64) -> Burst {
        let mut rng = stream(self.seed, &format!("handheld/burst/{index}"));
        let duration_s = rng.random_range(BURST_DURATION_S.0..BURST_DURATION_S.1);
        let offset = rng.random_range(0.0..BURST_SLOT_S - duration_s);
        let magnitude = G0 * rng.random_range(BURST_PEAK_G.0..BURST_PEAK_G.1);
        // A direction uniform on the sphere.
        let z: f64 = rng.random_range(-1.0..1.0);
        let azimuth = rng.random_range(0.0..TAU);
        let r = (1.0 - z * z).sqrt();
        let direction = Vector3::new(r * azimuth.cos(), r * azimuth.sin(), z);
        Burst {
            start_s: REST_S + RAMP_S + index as f64 * BURST_SLOT_S + offset,
            duration_s,
            peak: direction * magnitude,
        }
    }

    /// Position, velocity and acceleration of the bursts so far, ENU.
    fn translation(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let zero = Vector3::zeros();
        let first = REST_S + RAMP_S;
        if !self.bursts || t_s <= first {
            return (zero, zero, zero);
        }
        let slot = ((t_s - first) / BURST_SLOT_S).floor() as u64;
        // Every finished burst leaves its displacement A·T²/(2π); the current one is in motion.
        let mut position = zero;
        for index in 0..slot {
            let b = self.burst(index);
            position += b.peak * b.duration_s * b.duration_s / TAU;
        }
        let b = self.burst(slot);
        let u = (t_s - b.start_s).clamp(0.0, b.duration_s);
        let w = TAU / b.duration_s;
        let acceleration = if t_s > b.start_s && t_s < b.start_s + b.duration_s {
            b.peak * (w * u).sin()
        } else {
            zero
        };
        let velocity = b.peak * (1.0 - (w * u).cos()) / w;
        position += b.peak * (u - (w * u).sin() / w) / w;
        (position, velocity, acceleration)
    }
}

/// The fade-in: 0 before [`REST_S`], a raised cosine to 1 over [`RAMP_S`]; and its rate.
fn envelope(t_s: f64) -> (f64, f64) {
    let u = (t_s - REST_S) / RAMP_S;
    if u <= 0.0 {
        (0.0, 0.0)
    } else if u >= 1.0 {
        (1.0, 0.0)
    } else {
        let w = std::f64::consts::PI;
        (
            (1.0 - (w * u).cos()) / 2.0,
            w * (w * u).sin() / (2.0 * RAMP_S),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The swings stay within the limits, in the band, and within the rate bound; seeds differ.
    #[test]
    fn swings_respect_their_limits() {
        for seed in 0..50 {
            let h = Handheld::random(seed, false);
            for (axis, swings) in h.swings().iter().enumerate() {
                let reach: f64 = swings.iter().map(|w| w.amplitude_rad).sum();
                assert!(reach <= SWING_LIMITS_RAD[axis] + 1e-12);
                assert!(swings
                    .iter()
                    .all(|w| (SWING_BAND_HZ.0..=SWING_BAND_HZ.1).contains(&w.frequency_hz)));
            }
            let mut worst: f64 = 0.0;
            for i in 0..20_000 {
                let s = h.state(i as f64 * 0.01);
                worst = worst.max(s.euler_rates.abs().sum());
            }
            assert!(worst <= MAX_RATE_SUM_RAD_S, "seed {seed}: {worst}");
        }
        assert_ne!(Handheld::random(1, false), Handheld::random(2, false));
    }

    /// Velocity and acceleration are the derivatives of the bursts' position; a burst's peak is
    /// within 0.2–0.4 g and the device is at rest between bursts.
    #[test]
    fn bursts_are_consistent_and_of_the_stated_size() {
        let h = Handheld::random(3, true);
        let d = 1e-5;
        let mut peak: f64 = 0.0;
        for i in 0..6000 {
            let t = 8.0 + i as f64 * 0.0173;
            let (a, b, c) = (h.state(t - d), h.state(t), h.state(t + d));
            let v = (c.position - a.position) / (2.0 * d);
            assert!((v - b.velocity).norm() < 1e-5, "t={t}");
            let acc = (c.velocity - a.velocity) / (2.0 * d);
            assert!((acc - b.acceleration).norm() < 1e-3, "t={t}");
            peak = peak.max(b.acceleration.norm());
        }
        assert!(peak > 0.2 * G0 && peak < 0.4 * G0, "{peak}");
        for index in 0..10 {
            let burst = h.burst(index);
            let after = h.state(burst.start_s + burst.duration_s + 1e-6);
            assert!(after.velocity.norm() < 1e-4);
        }
        assert_eq!(
            Handheld::random(3, false).state(30.0).position,
            Vector3::zeros()
        );
    }
}

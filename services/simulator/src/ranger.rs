//! The simulated ultrasonic ranger (40 kHz pulse locator, §3 of the ultrasonic digest): the echo
//! delay from the true distance and the speed of sound in the current air (2.27), counted by a
//! 16-bit counter of 1 µs period, converted to metres with the speed of sound the ranger assumes.
//!
//! Validity policy (no NaN is ever published): when no echo is counted (a dropout, or a target
//! beyond the range) the counter runs to its end, `echo_count` is its saturation value,
//! `distance_m` is 0 and `valid` is false. A target nearer than the minimum range gives its
//! count but `distance_m` = 0 and `valid` = false too.

use rand::RngExt;
use rand_chacha::ChaCha20Rng;
use shm_types::RangeSample;

use crate::environment;
use crate::noise::normal;
use crate::truth::Truth;

/// What the ranger is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangerSettings {
    /// Echo counter period, s (1 µs, L2146).
    pub counter_period_s: f64,
    /// Counter width, bits (16: it saturates after 65.5 ms, 11.25 m).
    pub counter_bits: u32,
    /// Speed of sound the ranger converts with, m/s; the fusion daemon compensates for the air.
    pub assumed_speed_of_sound_m_s: f64,
    /// Nearest and farthest measurable target, m.
    pub min_range_m: f64,
    pub max_range_m: f64,
    /// Standard deviation of the echo-detection error, as a distance, m.
    pub distance_noise_m: f64,
    /// Probability that an echo is lost, per sample.
    pub dropout_probability: f64,
}

/// One running ranger.
#[derive(Debug, Clone)]
pub struct RangerSim {
    settings: RangerSettings,
    rng: ChaCha20Rng,
}

impl RangerSim {
    pub fn new(settings: RangerSettings, rng: ChaCha20Rng) -> Self {
        Self { settings, rng }
    }

    pub fn settings(&self) -> &RangerSettings {
        &self.settings
    }

    pub fn sample(&mut self, truth: &Truth, _dt: f64) -> RangeSample {
        let s = &self.settings;
        let saturated = ((1u64 << s.counter_bits.min(63)) - 1) as f64;
        let distance = environment::target_distance(truth.t_s);
        let speed = environment::speed_of_sound(&environment::air(truth.t_s));
        let detected = distance + s.distance_noise_m * normal(&mut self.rng);
        let lost = self.rng.random::<f64>() < s.dropout_probability;
        let count = (2.0 * detected / speed / s.counter_period_s)
            .round()
            .clamp(0.0, saturated);
        let beyond = distance > s.max_range_m || count >= saturated;
        let echo_count = if lost || beyond { saturated } else { count };
        let measured = echo_count * s.counter_period_s * s.assumed_speed_of_sound_m_s / 2.0;
        let valid = !lost && !beyond && distance >= s.min_range_m;
        RangeSample {
            echo_count: echo_count as u64,
            counter_period_s: s.counter_period_s,
            speed_of_sound_m_s: s.assumed_speed_of_sound_m_s,
            distance_m: if valid { measured } else { 0.0 },
            valid,
            ..Default::default()
        }
    }
}

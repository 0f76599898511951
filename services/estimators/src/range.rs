//! Ultrasonic range from the echo counter, compensated for the speed of sound (dissertation
//! §1.2.4, §2.4.1 and §6.1; digest motion-ultrasonic.md §3).
//!
//! `L = V·N·T_cl/2` (eq. 1.4, 2.28): N counter periods T_cl between the burst and the first
//! echo, V from the climate sample by [`SpeedModel`]. The printed approximate form (2.28),
//! `(165.63 + 0.296·t)·N·T_cl`, is (2.27) halved without humidity, pressure and wind; its wind
//! term is printed unhalved, a misprint (digest §3.1): the wind here enters through the full
//! speed, which the division by two halves.

use crate::rejected::Rejected;
use crate::speed_of_sound::{Climate, SpeedModel, Wind};

/// Settings of [`Rangefinder`]; defaults are the dissertation's device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangefinderSettings {
    /// Counter period T_cl, s (1 µs, L2146).
    pub counter_period_s: f64,
    /// Counter width: a count of 2^bits − 1 or more means no echo came back (16-bit, L2154).
    pub counter_bits: u32,
    /// The transducers' usable range, m (MA40B8S/R: 0.2–6 m, Table М.1).
    pub min_range_m: f64,
    pub max_range_m: f64,
    pub model: SpeedModel,
}

impl Default for RangefinderSettings {
    fn default() -> Self {
        Self {
            counter_period_s: 1e-6,
            counter_bits: 16,
            min_range_m: 0.2,
            max_range_m: 6.0,
            model: SpeedModel::Temperate,
        }
    }
}

/// A range with the speed of sound it was computed with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub distance_m: f64,
    pub speed_of_sound_m_s: f64,
}

/// Turns echo counts into compensated ranges, keeping the newest plausible climate sample.
#[derive(Debug, Clone)]
pub struct Rangefinder {
    settings: RangefinderSettings,
    climate: Climate,
    wind: Wind,
    rejected: u64,
}

impl Rangefinder {
    /// Starts at the nominal climate (20 °C, 65 %, 99.992 kPa) until a climate sample arrives.
    pub fn new(settings: RangefinderSettings) -> Self {
        Self {
            settings,
            climate: Climate::NOMINAL,
            wind: Wind::default(),
            rejected: 0,
        }
    }

    pub fn settings(&self) -> &RangefinderSettings {
        &self.settings
    }

    pub fn climate(&self) -> &Climate {
        &self.climate
    }

    /// Echo counts refused so far (no echo or outside the usable range).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Takes a climate sample; an implausible one is refused and the previous one kept.
    pub fn update_climate(&mut self, climate: Climate) -> Result<(), Rejected> {
        if !climate.is_plausible() {
            return Err(Rejected::Implausible {
                what: "climate sample",
            });
        }
        self.climate = climate;
        Ok(())
    }

    /// Sets the wind along the sound path (outdoors; zero indoors).
    pub fn set_wind(&mut self, wind: Wind) {
        self.wind = wind;
    }

    /// The speed of sound for the current climate, m/s.
    pub fn speed_of_sound(&self) -> f64 {
        self.settings.model.speed(&self.climate, self.wind)
    }

    /// The one-way range for `echo_count` counter periods.
    pub fn range(&mut self, echo_count: u64) -> Result<Range, Rejected> {
        let saturated = 1u64 << self.settings.counter_bits.min(63);
        if echo_count >= saturated - 1 {
            self.rejected += 1;
            return Err(Rejected::NoEcho { count: echo_count });
        }
        let speed = self.speed_of_sound();
        let distance = range_from_count(echo_count, self.settings.counter_period_s, speed);
        let s = &self.settings;
        if !(s.min_range_m..=s.max_range_m).contains(&distance) {
            self.rejected += 1;
            return Err(Rejected::OutOfRange {
                what: "ultrasonic range, m",
                value: distance,
                limit: if distance < s.min_range_m {
                    s.min_range_m
                } else {
                    s.max_range_m
                },
            });
        }
        Ok(Range {
            distance_m: distance,
            speed_of_sound_m_s: speed,
        })
    }
}

/// `L = 0.5·V·N·T_cl` (eq. 1.4).
pub fn range_from_count(echo_count: u64, counter_period_s: f64, speed_m_s: f64) -> f64 {
    0.5 * speed_m_s * echo_count as f64 * counter_period_s
}

/// The printed approximation of (2.28): `L ≅ (165.63 + 0.296·t)·N·T_cl`.
pub fn approximate_range(echo_count: u64, counter_period_s: f64, temperature_c: f64) -> f64 {
    (165.63 + 0.296 * temperature_c) * echo_count as f64 * counter_period_s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    // Digest motion-ultrasonic.md §5, #20: resolution 0.1716 mm at 20 °C with T_cl = 1 µs.
    #[test]
    fn v20_resolution() {
        close(range_from_count(1, 1e-6, 343.1) * 1000.0, 0.1716, 1e-4);
    }

    // #21: counter saturation at 2^16 µs = 0.0655 s, L_max = 11.25 m; 6 m ≈ 0.035 s.
    #[test]
    fn v21_counter_limits() {
        close(65536.0 * 1e-6, 0.0655, 1e-4);
        close(range_from_count(65536, 1e-6, 343.1), 11.25, 0.01);
        close(2.0 * 6.0 / 343.1, 0.035, 1e-3);
        let mut r = Rangefinder::new(RangefinderSettings::default());
        assert_eq!(r.range(65535), Err(Rejected::NoEcho { count: 65535 }));
        assert!(matches!(r.range(40_000), Err(Rejected::OutOfRange { .. })));
        assert!(matches!(r.range(100), Err(Rejected::OutOfRange { .. })));
        assert_eq!(r.rejected(), 3);
    }

    // #22, #23: the approximate (2.28) and the full (2.27)/2 at N = 10000.
    #[test]
    fn v22_v23_ranges_from_counts() {
        close(approximate_range(10_000, 1e-6, 20.0), 1.71550, 1e-5);
        close(approximate_range(10_000, 1e-6, 0.0), 1.65630, 1e-5);
        let mut r = Rangefinder::new(RangefinderSettings::default());
        let range = r.range(10_000).unwrap();
        close(range.distance_m, 1.71705, 1e-5);
        close(range.speed_of_sound_m_s, 343.4101, 5e-4);
    }

    #[test]
    fn the_climate_moves_the_range_and_bad_climate_is_refused() {
        let mut r = Rangefinder::new(RangefinderSettings::default());
        let warm = r.range(10_000).unwrap().distance_m;
        r.update_climate(Climate {
            temperature_c: 0.0,
            ..Climate::NOMINAL
        })
        .unwrap();
        let cold = r.range(10_000).unwrap().distance_m;
        // About 0.175 % per °C.
        close((warm - cold) / warm * 100.0 / 20.0, 0.172, 0.005);
        assert!(r
            .update_climate(Climate {
                humidity_percent: f64::NAN,
                ..Climate::NOMINAL
            })
            .is_err());
        assert_eq!(r.climate().temperature_c, 0.0);
    }
}

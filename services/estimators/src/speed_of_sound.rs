//! Speed of ultrasound in air from the climate, dissertation §2.4 (digest motion-ultrasonic.md §2).
//!
//! The author's linear models (2.27) for two temperature ranges, with the humidity and pressure
//! entering through the acoustic virtual temperature `t_AV = t + 0.275·(t + 273)·W/P` (L2117) and
//! the wind through `V_B·cos α` (L2123). W is relative humidity as a fraction and P is in kPa, as
//! in every worked example of the text; §6.1 cites these formulas as "(2.34)–(2.35)", a misnumbering
//! (digest §0). The text uses 273, not 273.15, in the humidity term; that is kept for parity with
//! its worked numbers.

/// One climate sample in SI units, as the climate driver publishes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Climate {
    pub temperature_c: f64,
    /// Relative humidity, % (0–100).
    pub humidity_percent: f64,
    pub pressure_pa: f64,
}

impl Climate {
    /// The nominal ("normal") conditions of §2.2.1 (L1905–1911): 20 °C, 65 %, 99.992 kPa.
    pub const NOMINAL: Climate = Climate {
        temperature_c: 20.0,
        humidity_percent: 65.0,
        pressure_pa: 99_992.0,
    };

    fn humidity_fraction(&self) -> f64 {
        self.humidity_percent / 100.0
    }

    fn pressure_kpa(&self) -> f64 {
        self.pressure_pa / 1000.0
    }

    /// Whether the sample is physically possible (finite, humidity 0–100 %, pressure positive
    /// and below 2 atm, temperature above absolute zero and below 150 °C).
    pub fn is_plausible(&self) -> bool {
        self.temperature_c.is_finite()
            && self.humidity_percent.is_finite()
            && self.pressure_pa.is_finite()
            && (-273.15..150.0).contains(&self.temperature_c)
            && (0.0..=100.0).contains(&self.humidity_percent)
            && self.pressure_pa > 1000.0
            && self.pressure_pa < 200_000.0
    }
}

/// Wind along the sound path: speed V_B and the angle α between the wind and the direction the
/// ultrasound arrives from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wind {
    pub speed_m_s: f64,
    pub angle_rad: f64,
}

impl Wind {
    fn along_path(&self) -> f64 {
        self.speed_m_s * self.angle_rad.cos()
    }
}

/// The author's linear fits (L2111–2113) and their temperature ranges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedModel {
    /// −10…+30 °C (temperate zone): V = 331.26 + 0.592·t.
    #[default]
    Temperate,
    /// −30…+80 °C (the MuRata transducers' range): V = 330.95 + 0.584·t.
    Wide,
}

impl SpeedModel {
    /// (intercept m/s, slope m/s per °C).
    fn coefficients(self) -> (f64, f64) {
        match self {
            SpeedModel::Temperate => (331.26, 0.592),
            SpeedModel::Wide => (330.95, 0.584),
        }
    }

    /// The temperature range the fit was made for, °C.
    pub fn range_c(self) -> (f64, f64) {
        match self {
            SpeedModel::Temperate => (-10.0, 30.0),
            SpeedModel::Wide => (-30.0, 80.0),
        }
    }

    /// (2.27): `V = a + b·t + b·0.275·(t + 273)·W/P + V_B·cos α`. The printed humidity
    /// coefficients 0.1628 and 0.1606 are b·0.275 rounded; the product is used here.
    pub fn speed(self, climate: &Climate, wind: Wind) -> f64 {
        let (a, b) = self.coefficients();
        a + b * acoustic_virtual_temperature(climate) + wind.along_path()
    }

    /// (2.30), indoors: humidity and pressure held at their nominal values, no wind.
    pub fn speed_indoor(self, temperature_c: f64) -> f64 {
        self.speed(
            &Climate {
                temperature_c,
                ..Climate::NOMINAL
            },
            Wind::default(),
        )
    }
}

/// `t_AV = t + 0.275·(t + 273)·W/P` (L2117), °C.
pub fn acoustic_virtual_temperature(climate: &Climate) -> f64 {
    let t = climate.temperature_c;
    t + 0.275 * (t + 273.0) * climate.humidity_fraction() / climate.pressure_kpa()
}

/// The classical model `V = 20.046·√T` (L2109), T in kelvin.
pub fn classical_speed(temperature_c: f64) -> f64 {
    20.046 * (temperature_c + 273.15).sqrt()
}

/// The empirical model `V = 331.4 + 0.6·t` (L2109).
pub fn empirical_speed(temperature_c: f64) -> f64 {
    331.4 + 0.6 * temperature_c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    // Digest motion-ultrasonic.md §5, #8: the empirical model's error against the classical one.
    #[test]
    fn v8_empirical_model_error_at_the_ends() {
        let err = |t: f64| (empirical_speed(t) / classical_speed(t) - 1.0) * 100.0;
        close(err(-100.0), 2.89, 0.01);
        close(err(200.0), 3.52, 0.01);
    }

    // #9: 343.1 m/s at 20 °C (20.046·√293 = 343.13).
    #[test]
    fn v9_classical_speed_at_20c() {
        close(classical_speed(20.0), 343.2, 0.1);
        close(20.046 * 293f64.sqrt(), 343.13, 0.005);
    }

    // #10: t_AV at the nominal conditions.
    #[test]
    fn v10_acoustic_virtual_temperature() {
        close(
            acoustic_virtual_temperature(&Climate::NOMINAL),
            20.5238,
            5e-5,
        );
    }

    // #11–#14: (2.27) and (2.30) at the nominal conditions, with and without wind.
    #[test]
    fn v11_to_v14_combined_models() {
        let nominal = Climate::NOMINAL;
        close(
            SpeedModel::Temperate.speed(&nominal, Wind::default()),
            343.4101,
            5e-4,
        );
        close(SpeedModel::Temperate.speed_indoor(20.0), 343.411, 1e-3);
        close(
            SpeedModel::Wide.speed(&nominal, Wind::default()),
            342.9359,
            5e-4,
        );
        // 342.937 is the printed (2.30) with its rounded 331.235 + 0.5851·t.
        close(SpeedModel::Wide.speed_indoor(20.0), 342.937, 1.5e-3);
        close(331.235 + 0.5851 * 20.0, 342.937, 1e-9);
        let downwind = Wind {
            speed_m_s: 5.0,
            angle_rad: 0.0,
        };
        let upwind = Wind {
            speed_m_s: 5.0,
            angle_rad: std::f64::consts::PI,
        };
        close(
            SpeedModel::Temperate.speed(&nominal, downwind),
            348.4101,
            5e-4,
        );
        close(
            SpeedModel::Temperate.speed(&nominal, upwind),
            338.4101,
            5e-4,
        );
    }

    // #15: the reduced (2.29) constants follow from W = 0.65.
    #[test]
    fn v15_reduced_model_constants() {
        close(0.592 * 0.275 * 0.65 * 273.0, 28.889, 2e-3);
        close(0.584 * 0.275 * 0.65 * 273.0, 28.498, 2e-3);
        close(0.275 * 0.65, 0.1788, 1e-4);
        // (2.30) indoor intercept and slope, from the model itself.
        let m = SpeedModel::Temperate;
        close(m.speed_indoor(0.0), 331.549, 1e-3);
        close(m.speed_indoor(1.0) - m.speed_indoor(0.0), 0.5931, 1e-4);
    }

    // #16 and #17: sensitivities.
    #[test]
    fn v16_v17_sensitivities() {
        close(0.6 / 343.1 * 100.0, 0.175, 1e-3);
        let humid = Climate {
            temperature_c: 20.0,
            humidity_percent: 100.0,
            pressure_pa: 90_000.0,
        };
        let dry = Climate {
            humidity_percent: 0.0,
            ..humid
        };
        let term = SpeedModel::Wide.speed(&humid, Wind::default())
            - SpeedModel::Wide.speed(&dry, Wind::default());
        close(term, 0.523, 1e-3);
    }

    // #18, #19: the BME280 error budget (L5329), ΔV for Δt = 0.5 °C, W 0.65 → 0.66, P 100 → 99.
    // At −30 °C it reproduces 0.299; at +80 °C the text prints 0.307 but its formula gives 0.302.
    #[test]
    fn v18_v19_bme280_budget() {
        let budget = |t: f64| {
            let before = Climate {
                temperature_c: t,
                humidity_percent: 65.0,
                pressure_pa: 100_000.0,
            };
            let after = Climate {
                temperature_c: t + 0.5,
                humidity_percent: 66.0,
                pressure_pa: 99_000.0,
            };
            let humidity =
                |c: &Climate| (c.temperature_c + 273.0) * c.humidity_fraction() / c.pressure_kpa();
            0.584 * (after.temperature_c - before.temperature_c)
                + 0.1606 * (humidity(&after) - humidity(&before))
        };
        close(budget(-30.0), 0.299, 5e-4);
        close(budget(80.0), 0.30198, 5e-5);
    }

    #[test]
    fn implausible_climate_is_recognised() {
        assert!(Climate::NOMINAL.is_plausible());
        assert!(!Climate {
            humidity_percent: 120.0,
            ..Climate::NOMINAL
        }
        .is_plausible());
        assert!(!Climate {
            pressure_pa: f64::NAN,
            ..Climate::NOMINAL
        }
        .is_plausible());
        assert!(!Climate {
            temperature_c: -300.0,
            ..Climate::NOMINAL
        }
        .is_plausible());
    }
}

//! The simulated climate sensor (BME280): the drifting air of [`crate::environment`] seen with a
//! 1 s response time (§3.4 of the ultrasonic digest), a per-run offset within the stated
//! accuracy, white noise and the output resolution.

use rand_chacha::ChaCha20Rng;
use shm_types::ClimateSample;

use crate::environment;
use crate::noise::{AxisNoise, NoiseFigures};
use crate::truth::Truth;

/// One climate channel (temperature °C, pressure Pa or humidity %).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClimateChannel {
    pub noise: NoiseFigures,
    /// Output resolution, unit; 0 for none.
    pub resolution: f64,
    /// First-order response time, s; 0 for an instant response.
    pub response_s: f64,
}

/// What a climate sensor is: temperature, pressure, humidity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClimateSettings {
    pub channels: [ClimateChannel; 3],
}

/// One running climate sensor.
#[derive(Debug, Clone)]
pub struct ClimateSim {
    settings: ClimateSettings,
    noise: [AxisNoise; 3],
    /// The sensing element's lagged value of each channel; `None` before the first sample.
    lagged: Option<[f64; 3]>,
    rng: ChaCha20Rng,
}

impl ClimateSim {
    pub fn new(settings: ClimateSettings, mut rng: ChaCha20Rng) -> Self {
        let noise = settings.channels.map(|c| AxisNoise::new(c.noise, &mut rng));
        Self {
            settings,
            noise,
            lagged: None,
            rng,
        }
    }

    pub fn sample(&mut self, truth: &Truth, dt: f64) -> ClimateSample {
        let air = environment::air(truth.t_s);
        let truth = [air.temperature_c, air.pressure_pa, air.humidity_percent];
        let lagged = match self.lagged {
            None => truth,
            Some(previous) => std::array::from_fn(|i| {
                let response_s = self.settings.channels[i].response_s;
                let k = if response_s > 0.0 {
                    1.0 - (-dt / response_s).exp()
                } else {
                    1.0
                };
                previous[i] + k * (truth[i] - previous[i])
            }),
        };
        self.lagged = Some(lagged);
        let out: [f64; 3] = std::array::from_fn(|i| {
            let value = lagged[i] + self.noise[i].step(dt, 0.0, &mut self.rng);
            let step = self.settings.channels[i].resolution;
            if step > 0.0 {
                (value / step).round() * step
            } else {
                value
            }
        });
        ClimateSample {
            temperature_c: out[0],
            pressure_pa: out[1],
            humidity_percent: out[2].clamp(0.0, 100.0),
            ..Default::default()
        }
    }
}

//! The pre-filters (§5.2, [`crate::prefilter`]) in front of the engine's input channels: each
//! channel runs its own filter over its values in time order (a vector channel, one per axis).
//! A filter passes a value, replaces it (the median, or the extrapolation of the last accepted
//! values) or refuses it; replaced and refused values are counted, and a refused sample does
//! not reach the estimators.

use crate::prefilter::{AxisPrefilter, Prefilter, PrefilterSettings as Filter};

use super::sample::Sample;

/// Which filter each input channel runs; [`Filter::None`] passes values through.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrefilterSettings {
    pub accelerometer: Filter,
    pub gyro: Filter,
    pub magnetometer: Filter,
    /// The ultrasonic one-way distance.
    pub range: Filter,
    /// The climate sensor's air temperature and pressure.
    pub air_temperature: Filter,
    pub air_pressure: Filter,
}

/// The running filters of every channel.
pub struct ChannelFilters {
    accelerometer: AxisPrefilter,
    gyro: AxisPrefilter,
    magnetometer: AxisPrefilter,
    range: Prefilter,
    air_temperature: Prefilter,
    air_pressure: Prefilter,
}

/// What the filters did to one sample.
pub enum Filtered {
    /// Every value passed unchanged.
    Passed(Sample),
    /// At least one value was replaced by its filter's estimate.
    Replaced(Sample),
    Refused,
}

impl ChannelFilters {
    pub fn new(settings: &PrefilterSettings) -> Self {
        Self {
            accelerometer: AxisPrefilter::new(settings.accelerometer),
            gyro: AxisPrefilter::new(settings.gyro),
            magnetometer: AxisPrefilter::new(settings.magnetometer),
            range: Prefilter::new(settings.range),
            air_temperature: Prefilter::new(settings.air_temperature),
            air_pressure: Prefilter::new(settings.air_pressure),
        }
    }

    fn replaced_so_far(&self) -> u64 {
        [&self.accelerometer, &self.gyro, &self.magnetometer]
            .iter()
            .flat_map(|f| f.rejected())
            .chain(
                [&self.range, &self.air_temperature, &self.air_pressure].map(Prefilter::rejected),
            )
            .sum()
    }

    /// `sample` after its channels' filters.
    pub fn apply(&mut self, sample: &Sample) -> Filtered {
        let before = self.replaced_so_far();
        let mut out = *sample;
        let passed = match &mut out {
            Sample::Imu(imu) => self
                .accelerometer
                .filter(&imu.specific_force)
                .and_then(|f| Ok((f, self.gyro.filter(&imu.angular_rate)?)))
                .map(|(f, w)| {
                    imu.specific_force = f;
                    imu.angular_rate = w;
                }),
            Sample::Magnetometer(m) => self
                .magnetometer
                .filter(&m.field_ut)
                .map(|f| m.field_ut = f),
            Sample::Ultrasonic(r) if r.valid => {
                self.range.filter(r.distance_m).map(|d| r.distance_m = d)
            }
            Sample::Climate(c) => self
                .air_temperature
                .filter(c.temperature_c)
                .and_then(|t| Ok((t, self.air_pressure.filter(c.pressure_pa)?)))
                .map(|(t, p)| {
                    c.temperature_c = t;
                    c.pressure_pa = p;
                }),
            Sample::Ultrasonic(_) | Sample::Gnss(_) | Sample::Odometry(_) => Ok(()),
        };
        match passed {
            Err(_) => Filtered::Refused,
            Ok(()) if self.replaced_so_far() != before => Filtered::Replaced(out),
            Ok(()) => Filtered::Passed(out),
        }
    }
}

//! Bosch BME280 temperature, pressure and humidity, through the `bme280` crate (embedded-hal
//! 1.0, maintained): it reads the chip's calibration and applies Bosch's compensation formulas,
//! which are the part worth not rewriting.
//!
//! Each sample is one forced-mode measurement (the crate's `measure`, which waits 40 ms for the
//! conversion), with the crate's defaults: ×2 temperature, ×16 pressure, ×1 humidity
//! oversampling and the IIR filter at 16, the data sheet's recommendation for indoor navigation.
//! At the default 10 Hz the wait fits in the period. The crate gives f32 values; f32 resolves
//! pressure to 0.008 Pa at 100 kPa, far below the chip's noise.

use bme280::i2c::BME280;
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use shm_types::ClimateSample;

pub struct Bme280<B, D> {
    chip: BME280<B>,
    delay: D,
}

impl<B: I2c, D: DelayNs> Bme280<B, D> {
    pub fn new(bus: B, address: u8, delay: D) -> Self {
        Bme280 {
            chip: BME280::new(bus, address),
            delay,
        }
    }

    /// Checks the chip id, resets it, reads its calibration and configures it.
    pub fn init(&mut self) -> Result<(), String> {
        self.chip
            .init(&mut self.delay)
            .map_err(|e| format!("BME280 init: {e:?}"))
    }

    /// One measurement; the caller sets the header.
    pub fn read(&mut self) -> Result<ClimateSample, String> {
        let m = self
            .chip
            .measure(&mut self.delay)
            .map_err(|e| format!("BME280 measurement: {e:?}"))?;
        Ok(ClimateSample {
            header: Default::default(),
            temperature_c: m.temperature as f64,
            pressure_pa: m.pressure as f64,
            humidity_percent: m.humidity as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::i2c::fake_bus::FakeChip;

    struct NoDelay;
    impl DelayNs for NoDelay {
        fn delay_ns(&mut self, _: u32) {}
    }

    // The data sheet's compensation example (BMP280 data sheet §3.12, the same formulas):
    // dig_T1..3, dig_P1..9, adc_T = 519888 → 25.08 °C, adc_P = 415148 → 100653.27 Pa.
    const T: [i32; 3] = [27504, 26435, -1000];
    const P: [i32; 9] = [36477, -10685, 3024, 2855, 140, -7, 15500, -14600, 6000];
    const ADC_T: u32 = 519_888;
    const ADC_P: u32 = 415_148;
    // Humidity calibration of a real chip, and a raw humidity reading.
    const H1: u8 = 75;
    const H2: i16 = 362;
    const H3: u8 = 0;
    const H4: i16 = 313;
    const H5: i16 = 50;
    const H6: i8 = 30;
    const ADC_H: u32 = 30_000;

    fn chip() -> FakeChip {
        let mut chip = FakeChip::new(0x76);
        chip.set(0xd0, &[0x60]);
        let mut calibration = Vec::new();
        calibration.extend((T[0] as u16).to_le_bytes());
        calibration.extend((T[1] as i16).to_le_bytes());
        calibration.extend((T[2] as i16).to_le_bytes());
        calibration.extend((P[0] as u16).to_le_bytes());
        for p in &P[1..] {
            calibration.extend((*p as i16).to_le_bytes());
        }
        chip.set(0x88, &calibration);
        chip.set(0xa1, &[H1]);
        let [h2_lo, h2_hi] = H2.to_le_bytes();
        let e4 = (H4 >> 4) as u8;
        let e5 = ((H4 & 0x0f) as u8) | (((H5 & 0x0f) as u8) << 4);
        let e6 = (H5 >> 4) as u8;
        chip.set(0xe1, &[h2_lo, h2_hi, H3, e4, e5, e6, H6 as u8]);
        let p = ADC_P << 4;
        let t = ADC_T << 4;
        chip.set(
            0xf7,
            &[
                (p >> 16) as u8,
                (p >> 8) as u8,
                p as u8,
                (t >> 16) as u8,
                (t >> 8) as u8,
                t as u8,
                (ADC_H >> 8) as u8,
                ADC_H as u8,
            ],
        );
        // Soft reset puts the chip back to sleep mode, as the real one does.
        chip.on_write = |registers, register, value| {
            if register == 0xe0 && value == 0xb6 {
                registers[0xf4] = 0;
            }
        };
        chip
    }

    /// The data sheet's floating-point humidity compensation.
    fn humidity(t_fine: f64) -> f64 {
        let v = t_fine - 76800.0;
        let v = (ADC_H as f64 - (H4 as f64 * 64.0 + H5 as f64 / 16384.0 * v))
            * (H2 as f64 / 65536.0
                * (1.0 + H6 as f64 / 67108864.0 * v * (1.0 + H3 as f64 / 67108864.0 * v)));
        (v * (1.0 - H1 as f64 * v / 524288.0)).clamp(0.0, 100.0)
    }

    #[test]
    fn compensated_values_match_the_data_sheet() {
        let mut bme = Bme280::new(chip(), 0x76, NoDelay);
        bme.init().unwrap();
        for _ in 0..2 {
            let s = bme.read().unwrap();
            assert!(
                (s.temperature_c - 25.08).abs() < 0.01,
                "{}",
                s.temperature_c
            );
            assert!(
                (s.pressure_pa - 100_653.27).abs() < 0.5,
                "{}",
                s.pressure_pa
            );
            let adc_t = ADC_T as f64;
            let (t1, t2, t3) = (T[0] as f64, T[1] as f64, T[2] as f64);
            let var1 = (adc_t / 16384.0 - t1 / 1024.0) * t2;
            let var2 = (adc_t / 131072.0 - t1 / 8192.0).powi(2) * t3;
            let expected = humidity(var1 + var2);
            assert!(
                (s.humidity_percent - expected).abs() < 0.1,
                "{} vs {expected}",
                s.humidity_percent
            );
            assert!(s.humidity_percent > 1.0 && s.humidity_percent < 99.0);
        }
    }

    #[test]
    fn a_missing_or_other_chip_is_an_error() {
        let mut other = chip();
        other.set(0xd0, &[0x55]);
        assert!(Bme280::new(other, 0x76, NoDelay).init().is_err());
        assert!(Bme280::new(chip(), 0x77, NoDelay).init().is_err());
    }
}

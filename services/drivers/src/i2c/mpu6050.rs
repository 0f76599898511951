//! InvenSense MPU-6050 accelerometer and gyro, register level.
//!
//! Written here rather than taken from the `mpu6050` crate (0.1.6): that crate is built on
//! embedded-hal 0.2 (not the 1.0 traits linux-embedded-hal and the BME280 crate use) and pulls
//! in an older nalgebra; what a driver needs is a dozen lines: check the identity, wake the
//! chip, pick the ranges, read the 14-byte burst.
//!
//! Ranges: ±2 g (16384 LSB/g) and ±250 °/s (131 LSB/(°/s)), the ones the dissertation used
//! (fusion-lns §6: about 1670 LSB per m/s² and 130 LSB per °/s). The digital low-pass filter is
//! left off (DLPF_CFG = 0): filtering belongs to the fusion daemon.
//!
//! Axes: the chip's axes are published as body axes (FLU): mount the board with its x mark
//! forward and its z mark up. Temperature: raw / 340 + 36.53 °C (register map, §4.18).

use embedded_hal::i2c::I2c;
use shm_types::ImuSample;

const WHO_AM_I: u8 = 0x75;
const WHO_AM_I_VALUE: u8 = 0x68;
const PWR_MGMT_1: u8 = 0x6b;
const CONFIG: u8 = 0x1a;
const GYRO_CONFIG: u8 = 0x1b;
const ACCEL_CONFIG: u8 = 0x1c;
const ACCEL_XOUT_H: u8 = 0x3b;

/// Awake, clocked from the X gyro's PLL (more stable than the internal oscillator).
const PWR_MGMT_1_RUN: u8 = 0x01;

pub const ACCEL_LSB_PER_G: f64 = 16384.0;
pub const GYRO_LSB_PER_DEG_S: f64 = 131.0;
const STANDARD_GRAVITY: f64 = 9.80665;

pub struct Mpu6050<B> {
    bus: B,
    address: u8,
}

#[derive(Debug, thiserror::Error)]
pub enum Mpu6050Error<E: std::fmt::Debug> {
    #[error("I2C transfer failed: {0:?}")]
    Bus(E),
    #[error("WHO_AM_I is {0:#04x}, not an MPU-6050 ({WHO_AM_I_VALUE:#04x})")]
    NotAnMpu6050(u8),
}

impl<B: I2c> Mpu6050<B> {
    /// The chip at `address` of `bus`; nothing is sent before [`Mpu6050::init`].
    pub fn new(bus: B, address: u8) -> Self {
        Mpu6050 { bus, address }
    }

    /// Checks the chip's identity and configures it (again, after a failure).
    pub fn init(&mut self) -> Result<(), Mpu6050Error<B::Error>> {
        let (bus, address) = (&mut self.bus, self.address);
        let mut id = [0u8];
        bus.write_read(address, &[WHO_AM_I], &mut id)
            .map_err(Mpu6050Error::Bus)?;
        // The register holds the address's upper six bits: 0x68 whatever AD0 is.
        if id[0] & 0x7e != WHO_AM_I_VALUE {
            return Err(Mpu6050Error::NotAnMpu6050(id[0]));
        }
        for (register, value) in [
            (PWR_MGMT_1, PWR_MGMT_1_RUN),
            (CONFIG, 0x00),
            (GYRO_CONFIG, 0x00),
            (ACCEL_CONFIG, 0x00),
        ] {
            bus.write(address, &[register, value])
                .map_err(Mpu6050Error::Bus)?;
        }
        Ok(())
    }

    /// One sample in SI units; the caller sets the header.
    pub fn read(&mut self) -> Result<ImuSample, Mpu6050Error<B::Error>> {
        let mut raw = [0u8; 14];
        self.bus
            .write_read(self.address, &[ACCEL_XOUT_H], &mut raw)
            .map_err(Mpu6050Error::Bus)?;
        let word = |i: usize| i16::from_be_bytes([raw[2 * i], raw[2 * i + 1]]) as f64;
        let accel = |i| word(i) / ACCEL_LSB_PER_G * STANDARD_GRAVITY;
        let gyro = |i| (word(i) / GYRO_LSB_PER_DEG_S).to_radians();
        Ok(ImuSample {
            header: Default::default(),
            specific_force_m_s2: [accel(0), accel(1), accel(2)],
            angular_rate_rad_s: [gyro(4), gyro(5), gyro(6)],
            temperature_c: word(3) / 340.0 + 36.53,
        })
    }

    pub fn release(self) -> B {
        self.bus
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::i2c::fake_bus::FakeChip;

    fn chip() -> FakeChip {
        let mut chip = FakeChip::new(0x68);
        chip.set(WHO_AM_I, &[0x68]);
        chip.set(PWR_MGMT_1, &[0x40]); // reset value: asleep
        chip
    }

    #[test]
    fn wakes_the_chip_and_sets_the_ranges() {
        let mut mpu = Mpu6050::new(chip(), 0x68);
        mpu.init().unwrap();
        let chip = mpu.release();
        assert_eq!(chip.written(PWR_MGMT_1), Some(0x01));
        assert_eq!(chip.written(GYRO_CONFIG), Some(0x00));
        assert_eq!(chip.written(ACCEL_CONFIG), Some(0x00));
        assert_eq!(chip.written(CONFIG), Some(0x00));
    }

    #[test]
    fn converts_the_burst_to_si_units() {
        let mut chip = chip();
        // ax = 0, ay = -8192 (-0.5 g), az = 16384 (1 g); temp raw -521; gx = 131 (1 °/s),
        // gy = -262, gz = 32767.
        let words: [i16; 7] = [0, -8192, 16384, -521, 131, -262, 32767];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_be_bytes()).collect();
        chip.set(ACCEL_XOUT_H, &bytes);
        let mut mpu = Mpu6050::new(chip, 0x68);
        mpu.init().unwrap();
        let s = mpu.read().unwrap();
        assert_eq!(s.specific_force_m_s2[0], 0.0);
        assert!((s.specific_force_m_s2[1] + 0.5 * 9.80665).abs() < 1e-12);
        assert!((s.specific_force_m_s2[2] - 9.80665).abs() < 1e-12);
        assert!((s.angular_rate_rad_s[0] - 1f64.to_radians()).abs() < 1e-15);
        assert!((s.angular_rate_rad_s[1] + 2f64.to_radians()).abs() < 1e-15);
        assert!((s.angular_rate_rad_s[2] - (32767.0 / 131.0f64).to_radians()).abs() < 1e-12);
        assert!((s.temperature_c - (-521.0 / 340.0 + 36.53)).abs() < 1e-12);
    }

    #[test]
    fn another_chip_or_no_chip_is_an_error() {
        let mut wrong = chip();
        wrong.set(WHO_AM_I, &[0x19]);
        let result = Mpu6050::new(wrong, 0x68).init();
        assert!(matches!(result, Err(Mpu6050Error::NotAnMpu6050(0x19))));
        let result = Mpu6050::new(chip(), 0x69).init();
        assert!(matches!(result, Err(Mpu6050Error::Bus(_))));
        let mut mpu = Mpu6050::new(chip(), 0x68);
        mpu.init().unwrap();
        mpu.bus.fail = Some(embedded_hal::i2c::ErrorKind::Bus);
        assert!(matches!(mpu.read(), Err(Mpu6050Error::Bus(_))));
        // The chip answers again: init and read recover.
        mpu.bus.fail = None;
        mpu.init().unwrap();
        assert!(mpu.read().is_ok());
    }
}

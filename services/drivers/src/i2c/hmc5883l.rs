//! Honeywell HMC5883L magnetometer, register level.
//!
//! Written here: the `hmc5883l` crate (1.0.2) talks to the old `i2cdev` 0.3 directly instead of
//! through embedded-hal, so it can be neither tested against a register-level bus nor share the
//! bus type of the other chips; the chip needs one identity read, one configuration write and a
//! six-byte read.
//!
//! Configuration: one sample per measurement (no on-chip averaging: filtering belongs to the
//! fusion daemon), 75 Hz output, continuous mode, gain 1090 LSB/Ga (±1.3 Ga, the Earth's field
//! fits with margin). 1 Ga = 100 µT, so a count is 1/10.9 µT.
//!
//! The data registers come in X, Z, Y order. A reading of −4096 on an axis is the chip's
//! overflow marker: that sample is refused rather than published as a huge field.
//! Axes: as for the MPU-6050, the chip's axes are the body axes (x mark forward, z mark up).

use embedded_hal::i2c::I2c;
use shm_types::MagSample;

const CONFIG_A: u8 = 0x00;
const CONFIG_B: u8 = 0x01;
const MODE: u8 = 0x02;
const DATA_X_MSB: u8 = 0x03;
const IDENTIFICATION_A: u8 = 0x0a;

/// 1 sample averaged, 75 Hz, normal measurement.
const CONFIG_A_VALUE: u8 = 0x18;
/// Gain 1090 LSB/Ga.
const CONFIG_B_VALUE: u8 = 0x20;
const MODE_CONTINUOUS: u8 = 0x00;
const OVERFLOW: i16 = -4096;

pub const LSB_PER_UT: f64 = 10.9;

pub struct Hmc5883l<B> {
    bus: B,
    address: u8,
}

#[derive(Debug, thiserror::Error)]
pub enum Hmc5883lError<E: std::fmt::Debug> {
    #[error("I2C transfer failed: {0:?}")]
    Bus(E),
    #[error("identification registers read {0:?}, not \"H43\" (no HMC5883L here)")]
    NotAnHmc5883l([u8; 3]),
    #[error("measurement overflow (field beyond ±1.3 Ga on an axis)")]
    Overflow,
}

impl<B: I2c> Hmc5883l<B> {
    /// The chip at `address` of `bus`; nothing is sent before [`Hmc5883l::init`].
    pub fn new(bus: B, address: u8) -> Self {
        Hmc5883l { bus, address }
    }

    /// Checks the chip's identity and configures it (again, after a failure).
    pub fn init(&mut self) -> Result<(), Hmc5883lError<B::Error>> {
        let (bus, address) = (&mut self.bus, self.address);
        let mut id = [0u8; 3];
        bus.write_read(address, &[IDENTIFICATION_A], &mut id)
            .map_err(Hmc5883lError::Bus)?;
        if &id != b"H43" {
            return Err(Hmc5883lError::NotAnHmc5883l(id));
        }
        for (register, value) in [
            (CONFIG_A, CONFIG_A_VALUE),
            (CONFIG_B, CONFIG_B_VALUE),
            (MODE, MODE_CONTINUOUS),
        ] {
            bus.write(address, &[register, value])
                .map_err(Hmc5883lError::Bus)?;
        }
        Ok(())
    }

    /// One sample in µT; the caller sets the header.
    pub fn read(&mut self) -> Result<MagSample, Hmc5883lError<B::Error>> {
        let mut raw = [0u8; 6];
        self.bus
            .write_read(self.address, &[DATA_X_MSB], &mut raw)
            .map_err(Hmc5883lError::Bus)?;
        let word = |i: usize| i16::from_be_bytes([raw[2 * i], raw[2 * i + 1]]);
        let (x, z, y) = (word(0), word(1), word(2));
        if [x, y, z].contains(&OVERFLOW) {
            return Err(Hmc5883lError::Overflow);
        }
        Ok(MagSample {
            header: Default::default(),
            field_ut: [x, y, z].map(|c| c as f64 / LSB_PER_UT),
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
        let mut chip = FakeChip::new(0x1e);
        chip.set(IDENTIFICATION_A, b"H43");
        chip
    }

    #[test]
    fn configures_gain_rate_and_continuous_mode() {
        let mut hmc = Hmc5883l::new(chip(), 0x1e);
        hmc.init().unwrap();
        let chip = hmc.release();
        assert_eq!(chip.written(CONFIG_A), Some(0x18));
        assert_eq!(chip.written(CONFIG_B), Some(0x20));
        assert_eq!(chip.written(MODE), Some(0x00));
    }

    #[test]
    fn reads_x_z_y_order_in_microtesla() {
        let mut chip = chip();
        // X = 218 (20 µT), Z = -436 (-40 µT), Y = -109 (-10 µT).
        let bytes: Vec<u8> = [218i16, -436, -109]
            .iter()
            .flat_map(|w| w.to_be_bytes())
            .collect();
        chip.set(DATA_X_MSB, &bytes);
        let mut hmc = Hmc5883l::new(chip, 0x1e);
        hmc.init().unwrap();
        let f = hmc.read().unwrap().field_ut;
        assert!((f[0] - 20.0).abs() < 1e-12);
        assert!((f[1] + 10.0).abs() < 1e-12);
        assert!((f[2] + 40.0).abs() < 1e-12);
    }

    #[test]
    fn overflow_and_wrong_chip_are_errors() {
        let mut chip = chip();
        chip.set(DATA_X_MSB, &[0, 1, 0xf0, 0x00, 0, 2]);
        let mut hmc = Hmc5883l::new(chip, 0x1e);
        hmc.init().unwrap();
        assert!(matches!(hmc.read(), Err(Hmc5883lError::Overflow)));
        let mut other = FakeChip::new(0x1e);
        other.set(IDENTIFICATION_A, b"XYZ");
        let result = Hmc5883l::new(other, 0x1e).init();
        assert!(matches!(result, Err(Hmc5883lError::NotAnHmc5883l(_))));
    }
}

//! Linux I2C (i2c-dev): an MPU-6050, an HMC5883L or a BME280 on a bus such as `/dev/i2c-1`,
//! through `linux-embedded-hal`'s embedded-hal 1.0 bus, polled at the process's rate.
//!
//! The sample time is `CLOCK_MONOTONIC` just before the read. A failed read (the chip stopped
//! answering, a magnetometer overflow) publishes nothing for that tick: it is counted, logged at
//! a limited rate, and the chip is initialised again before the next read, so a chip that lost
//! power comes back by itself. A chip that cannot be initialised at start is an error exit.

mod bme280;
#[cfg(test)]
mod fake_bus;
mod hmc5883l;
mod mpu6050;

use linux_embedded_hal::{Delay, I2cdev};
use shm_types::Payload;
use shmfusion_config::{I2cDevice, I2cSettings};
use shmfusion_formats::Problem;
use shmfusion_process::ProcessContext;

use crate::bad_input::BadInput;

pub use self::bme280::Bme280;
pub use self::hmc5883l::Hmc5883l;
pub use self::mpu6050::Mpu6050;

/// A chip the loop can (re)initialise and read.
trait Chip {
    type Sample: Payload;
    fn init(&mut self) -> Result<(), String>;
    fn read(&mut self) -> Result<Self::Sample, (Problem, String)>;
}

impl Chip for Mpu6050<I2cdev> {
    type Sample = shm_types::ImuSample;
    fn init(&mut self) -> Result<(), String> {
        Mpu6050::init(self).map_err(|e| e.to_string())
    }
    fn read(&mut self) -> Result<Self::Sample, (Problem, String)> {
        Mpu6050::read(self).map_err(|e| (Problem::Format, e.to_string()))
    }
}

impl Chip for Hmc5883l<I2cdev> {
    type Sample = shm_types::MagSample;
    fn init(&mut self) -> Result<(), String> {
        Hmc5883l::init(self).map_err(|e| e.to_string())
    }
    fn read(&mut self) -> Result<Self::Sample, (Problem, String)> {
        Hmc5883l::read(self).map_err(|e| {
            let problem = match e {
                hmc5883l::Hmc5883lError::Overflow => Problem::Value,
                _ => Problem::Format,
            };
            (problem, e.to_string())
        })
    }
}

impl Chip for Bme280<I2cdev, Delay> {
    type Sample = shm_types::ClimateSample;
    fn init(&mut self) -> Result<(), String> {
        Bme280::init(self)
    }
    fn read(&mut self) -> Result<Self::Sample, (Problem, String)> {
        Bme280::read(self).map_err(|e| (Problem::Format, e))
    }
}

pub fn run(context: ProcessContext, settings: &I2cSettings) -> anyhow::Result<()> {
    let bus = I2cdev::new(&settings.bus)
        .map_err(|e| anyhow::anyhow!("{}: cannot open the I2C bus: {e}", settings.bus.display()))?;
    let address = settings.address;
    tracing::info!(
        bus = %settings.bus.display(),
        device = settings.device.name(),
        address = format!("{address:#04x}"),
        "reading I2C device"
    );
    match settings.device {
        I2cDevice::Mpu6050 => poll(context, Mpu6050::new(bus, address)),
        I2cDevice::Hmc5883l => poll(context, Hmc5883l::new(bus, address)),
        I2cDevice::Bme280 => poll(context, Bme280::new(bus, address, Delay)),
    }
}

/// Initialises `chip`, then reads it on the driver's fixed-rate loop.
fn poll<C: Chip>(context: ProcessContext, mut chip: C) -> anyhow::Result<()> {
    chip.init().map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut bad = BadInput::default();
    let mut healthy = true;
    crate::publish_loop::run_fallible(context, crate::publish_loop::Stamp::Read, move |_| {
        if !healthy {
            if let Err(e) = chip.init() {
                bad.report(Problem::Format, &e);
                return None;
            }
            tracing::info!("device initialised again");
            healthy = true;
        }
        match chip.read() {
            Ok(sample) => Some(sample),
            Err((problem, e)) => {
                bad.report(problem, &e);
                healthy = false;
                None
            }
        }
    })
}

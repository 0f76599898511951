//! Sensor drivers. Each driver samples its source at the configured rate on an absolute-deadline
//! schedule, stamps the acquisition time, converts to SI units and publishes; calibration and
//! filtering belong to the fusion daemon. The `sim` source computes what a sensor on the
//! simulated robot would read (`shmfusion-sim`), from one trajectory shared by every driver; the
//! `replay`, `serial` and `i2c` sources read recordings and real devices.

pub mod bad_input;
pub mod i2c;
pub mod publish_loop;
pub mod replay;
pub mod sensor_publisher;
pub mod serial;
pub mod sim;
pub mod source;
pub mod stall;

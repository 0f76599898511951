//! shmfusion-analysis: the math behind `shmfusion calibrate`, `shmfusion allan` and
//! `shmfusion plan-rates`. Pure functions over streamed inputs; the only I/O is reading the
//! tools' CSV inputs from any `Read` and the polling-program loader.

pub mod allan;
pub mod calibration;
pub mod input;
pub mod rates;

pub use input::InputError;

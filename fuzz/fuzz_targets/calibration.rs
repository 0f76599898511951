//! The calibration tables of `shmfusion calibrate` and their fits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_analysis::calibration::{accel, gyro, mag};

fuzz_target!(|data: &[u8]| {
    if let Ok(u) = accel::read_positions("fuzz.csv", data) {
        let _ = accel::fit(&u, 9.81);
    }
    if let Ok(d) = gyro::read("fuzz.csv", data) {
        let _ = gyro::fit(&d, 9.81, "fuzz.csv");
    }
    if let Ok(d) = mag::read("fuzz.csv", data) {
        let _ = mag::fit(&d, 18964.0, -46962.0, "fuzz.csv");
    }
});

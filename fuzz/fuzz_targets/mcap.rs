//! shmfusion's MCAP logs (the reader takes a path: each input is written to a file first).
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_formats::{open_time_ordered, Format};

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("shmfusion-fuzz-{}.mcap", std::process::id()));
    std::fs::write(&path, data).expect("write the case");
    if let Ok(records) = open_time_ordered(&path, &Format::Mcap) {
        records.count();
    }
});

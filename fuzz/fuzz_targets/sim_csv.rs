//! The simulator's CSV, as `shmfusion replay` reads it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_sim::csv::SimCsvReader;

fuzz_target!(|data: &[u8]| {
    if let Ok(reader) = SimCsvReader::new(data, "fuzz.csv") {
        reader.count();
    }
});

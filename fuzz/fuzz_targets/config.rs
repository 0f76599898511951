//! The pipeline configuration (TOML), as every process reads it.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = shmfusion_config::Config::parse(&text, "fuzz.toml");
});

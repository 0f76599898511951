//! `plan-rates --json` output, as a configuration's `polling_program` loads it.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = shmfusion_analysis::rates::PollingProgram::from_plan_json(&text);
});

//! The dissertation's device lines, as a recording or from a serial device.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_formats::device::DeviceFormat;
use shmfusion_formats::text_file::TextFile;
use shmfusion_formats::DeviceScale;

fuzz_target!(|data: &[u8]| {
    let format = DeviceFormat {
        scale: DeviceScale::default(),
    };
    TextFile::new("fuzz.txt".as_ref(), data, format).count();
});

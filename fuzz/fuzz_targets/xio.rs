//! x-io CSV rows, as `shmfusion replay` and the replay driver read them.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_formats::text_file::TextFile;
use shmfusion_formats::xio::XioFormat;

fuzz_target!(|data: &[u8]| {
    let _ = shmfusion_formats::sniff::content(data);
    TextFile::new("fuzz.csv".as_ref(), data, XioFormat::default()).count();
});

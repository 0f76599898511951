//! NMEA sentences: the file reader, and every line with its checksum made valid so that the
//! fields are reached.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shmfusion_formats::nmea::{parse_sentence, NmeaFormat};
use shmfusion_formats::text_file::TextFile;
use shmfusion_formats::NmeaSettings;

fuzz_target!(|data: &[u8]| {
    TextFile::new("fuzz.nmea".as_ref(), data, NmeaFormat::new(NmeaSettings::default())).count();
    for line in String::from_utf8_lossy(data).lines() {
        if let Some((body, _)) = line.strip_prefix('$').and_then(|l| l.rsplit_once('*')) {
            let sum = body.bytes().fold(0u8, |x, b| x ^ b);
            let _ = parse_sentence(&format!("${body}*{sum:02X}"));
        }
    }
});

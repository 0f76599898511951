//! The real x-io recording (`shared/data/xio-fusion/sensor_data.csv`) reads completely.

use std::path::PathBuf;

use shmfusion_formats::{open, Format, SensorSample};

/// The x-io recording: `$SHMFUSION_DATA/xio-fusion/sensor_data.csv`, or `shared/data/...` in the
/// nearest ancestor of this crate that has it (the repository sits beside `shared/`).
fn xio_file() -> PathBuf {
    const REL: &str = "xio-fusion/sensor_data.csv";
    if let Some(dir) = std::env::var_os("SHMFUSION_DATA") {
        return PathBuf::from(dir).join(REL);
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|a| a.join("shared/data").join(REL))
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{REL} not found beside any ancestor of {}", here.display()))
}

#[test]
fn every_row_becomes_an_imu_and_a_magnetometer_sample() {
    let (mut imu, mut mag, mut last_ns) = (0usize, 0usize, 0u64);
    let mut gravity = 0.0;
    for item in open(&xio_file(), &Format::Xio).unwrap() {
        let record = item.unwrap_or_else(|e| panic!("{e}"));
        assert!(
            record.sample_ns() >= last_ns,
            "time goes back at {}",
            record.sample_ns()
        );
        last_ns = record.sample_ns();
        match record {
            SensorSample::Imu(s) => {
                imu += 1;
                if imu == 1 {
                    let f = s.specific_force_m_s2;
                    gravity = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
                }
            }
            SensorSample::Magnetometer(_) => mag += 1,
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!((imu, mag), (13_514, 13_514));
    // At rest at the start: |f| is gravity, in m/s² now.
    assert!((gravity - 9.78).abs() < 0.1, "{gravity}");
    // 13,514 rows at 100 Hz: about 135 s.
    assert!((last_ns as f64 / 1e9 - 135.0).abs() < 2.0, "{last_ns}");
}

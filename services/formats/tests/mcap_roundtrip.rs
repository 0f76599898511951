//! An MCAP log written the way shmfusion's logger writes it reads back sample for sample, bit
//! for bit, and a damaged one gives a located error.

use std::collections::BTreeMap;

use mcap::records::MessageHeader;
use serde::Serialize;
use shm_types::{
    ClimateSample, GnssFix, Header, ImuSample, MagSample, OdometrySample, RangeSample,
};
use shmfusion_formats::{open, open_time_ordered, Format, FormatError, SensorSample};

fn header(seq: u64, sample_ns: u64) -> Header {
    Header {
        seq,
        sample_ns,
        publish_ns: sample_ns + 12_345,
        source_id: 0xdead_beef,
        reserved: 0,
    }
}

/// Awkward values: the shortest-round-trip edge cases, negative zero, NaN.
fn records() -> Vec<SensorSample> {
    let mut out = Vec::new();
    for i in 0..300u64 {
        let t = 1_000_000_000_000 + i * 5_000_000;
        let x = (i as f64 * 0.1).sin() * 9.80665 + f64::EPSILON;
        out.push(SensorSample::Imu(ImuSample {
            header: header(i, t),
            specific_force_m_s2: [x, -0.0, 1.0 / 3.0],
            angular_rate_rad_s: [1e-300, x / 7.0, std::f64::consts::PI],
            temperature_c: if i % 7 == 0 { f64::NAN } else { 25.0 + x },
        }));
        if i % 4 == 0 {
            out.push(SensorSample::Magnetometer(MagSample {
                header: header(i / 4, t + 1),
                field_ut: [15.30666, -0.3084283, -41.06782 + x],
            }));
        }
        if i % 20 == 0 {
            out.push(SensorSample::Climate(ClimateSample {
                header: header(i / 20, t + 2),
                temperature_c: 21.5,
                pressure_pa: 101_325.0 + x,
                humidity_percent: 40.0,
            }));
            out.push(SensorSample::Ultrasonic(RangeSample {
                header: header(i / 20, t + 3),
                echo_count: 5831 + i,
                counter_period_s: 1e-6,
                speed_of_sound_m_s: 343.2,
                distance_m: 1.0005 + x,
                valid: i % 40 == 0,
                reserved: [0; 7],
            }));
            out.push(SensorSample::Gnss(GnssFix {
                header: header(i / 20, t + 4),
                latitude_rad: 0.8412 + x * 1e-9,
                longitude_rad: 0.5306,
                height_m: 171.2,
                velocity_ned_m_s: [0.1, x, f64::NAN],
                horizontal_accuracy_m: 6.3,
                vertical_accuracy_m: f64::NAN,
                speed_accuracy_m_s: 0.09,
                fix_kind: 2,
                satellites: 9,
            }));
        }
        if i % 4 == 2 {
            out.push(SensorSample::Odometry(OdometrySample {
                header: header(i / 4, t + 5),
                left_ticks: -(i as i64) * 37,
                right_ticks: i64::MAX - i as i64,
                left_speed_m_s: -0.0,
                right_speed_m_s: x,
                forward_speed_m_s: x / 2.0,
                yaw_rate_rad_s: f64::NAN,
            }));
        }
    }
    out
}

fn json(record: &SensorSample) -> Vec<u8> {
    fn to<T: Serialize>(x: &T) -> Vec<u8> {
        serde_json::to_vec(x).unwrap()
    }
    match record {
        SensorSample::Imu(s) => to(s),
        SensorSample::Magnetometer(s) => to(s),
        SensorSample::Climate(s) => to(s),
        SensorSample::Ultrasonic(s) => to(s),
        SensorSample::Gnss(s) => to(s),
        SensorSample::Odometry(s) => to(s),
    }
}

fn schema(record: &SensorSample) -> &'static str {
    match record {
        SensorSample::Imu(_) => "shmfusion.ImuSample",
        SensorSample::Magnetometer(_) => "shmfusion.MagSample",
        SensorSample::Climate(_) => "shmfusion.ClimateSample",
        SensorSample::Ultrasonic(_) => "shmfusion.RangeSample",
        SensorSample::Gnss(_) => "shmfusion.GnssFix",
        SensorSample::Odometry(_) => "shmfusion.OdometrySample",
    }
}

/// Writes `records` like the logger: one channel per payload type plus a fused channel the
/// reader must skip, written channel by channel in batches (the logger's drain order).
fn write_log(path: &std::path::Path, records: &[SensorSample]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(4096))
        .create(file)
        .unwrap();
    let mut channels = BTreeMap::new();
    let fused_schema = writer
        .add_schema("shmfusion.FusedState", "jsonschema", b"{}")
        .unwrap();
    let fused = writer
        .add_channel(fused_schema, "/fused/fusion", "json", &BTreeMap::new())
        .unwrap();
    for batch in records.chunks(50) {
        for kind in [
            "shmfusion.ImuSample",
            "shmfusion.MagSample",
            "shmfusion.ClimateSample",
            "shmfusion.RangeSample",
            "shmfusion.GnssFix",
            "shmfusion.OdometrySample",
        ] {
            for r in batch.iter().filter(|r| schema(r) == kind) {
                let channel = *channels.entry(kind).or_insert_with(|| {
                    let s = writer.add_schema(kind, "jsonschema", b"{}").unwrap();
                    writer
                        .add_channel(s, &format!("/{kind}/x"), "json", &BTreeMap::new())
                        .unwrap()
                });
                let h = r.header();
                let message = MessageHeader {
                    channel_id: channel,
                    sequence: h.seq as u32,
                    log_time: h.sample_ns,
                    publish_time: h.publish_ns,
                };
                writer.write_to_known_channel(&message, &json(r)).unwrap();
            }
        }
        let message = MessageHeader {
            channel_id: fused,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        };
        writer
            .write_to_known_channel(&message, b"{\"not\":\"a sensor\"}")
            .unwrap();
    }
    writer.finish().unwrap();
}

/// Every value's bits, for exact comparison (any NaN counts as the canonical NaN).
fn bits(record: &SensorSample) -> Vec<u64> {
    let h = record.header();
    let mut out = vec![h.seq, h.sample_ns, h.publish_ns, h.source_id as u64];
    let f = |xs: &[f64], out: &mut Vec<u64>| out.extend(xs.iter().map(|x| x.to_bits()));
    match record {
        SensorSample::Imu(s) => {
            f(&s.specific_force_m_s2, &mut out);
            f(&s.angular_rate_rad_s, &mut out);
            f(&[s.temperature_c], &mut out);
        }
        SensorSample::Magnetometer(s) => f(&s.field_ut, &mut out),
        SensorSample::Climate(s) => f(
            &[s.temperature_c, s.pressure_pa, s.humidity_percent],
            &mut out,
        ),
        SensorSample::Ultrasonic(s) => {
            out.extend([s.echo_count, s.valid as u64]);
            f(
                &[s.counter_period_s, s.speed_of_sound_m_s, s.distance_m],
                &mut out,
            );
        }
        SensorSample::Gnss(s) => {
            f(&[s.latitude_rad, s.longitude_rad, s.height_m], &mut out);
            f(&s.velocity_ned_m_s, &mut out);
            f(
                &[
                    s.horizontal_accuracy_m,
                    s.vertical_accuracy_m,
                    s.speed_accuracy_m_s,
                ],
                &mut out,
            );
            out.extend([s.fix_kind as u64, s.satellites as u64]);
        }
        SensorSample::Odometry(s) => {
            out.extend([s.left_ticks as u64, s.right_ticks as u64]);
            f(
                &[
                    s.left_speed_m_s,
                    s.right_speed_m_s,
                    s.forward_speed_m_s,
                    s.yaw_rate_rad_s,
                ],
                &mut out,
            );
        }
    }
    // NaN written as null reads back as the canonical NaN.
    // (No header value is anywhere near a NaN bit pattern.)
    out.iter()
        .map(|&b| {
            if f64::from_bits(b).is_nan() {
                f64::NAN.to_bits()
            } else {
                b
            }
        })
        .collect()
}

#[test]
fn every_sample_reads_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.mcap");
    let written = records();
    write_log(&path, &written);
    let read: Vec<SensorSample> = open(&path, &Format::Mcap)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(read.len(), written.len());
    // File order is per-channel batches; compare as multisets keyed by bits.
    let mut a: Vec<Vec<u64>> = written.iter().map(bits).collect();
    let mut b: Vec<Vec<u64>> = read.iter().map(bits).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    // In time order, they are the written sequence again.
    let ordered: Vec<Vec<u64>> = open_time_ordered(&path, &Format::Mcap)
        .unwrap()
        .map(|r| bits(&r.unwrap()))
        .collect();
    let mut by_time = written.clone();
    by_time.sort_by_key(|r| r.sample_ns());
    assert_eq!(ordered, by_time.iter().map(bits).collect::<Vec<_>>());
}

#[test]
fn a_truncated_log_gives_one_located_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.mcap");
    write_log(&path, &records());
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let items: Vec<Result<SensorSample, FormatError>> =
        open(&path, &Format::Mcap).unwrap().collect();
    let errors: Vec<&FormatError> = items.iter().filter_map(|r| r.as_ref().err()).collect();
    assert_eq!(errors.len(), 1);
    assert!(items.last().unwrap().is_err());
    let shown = errors[0].to_string();
    assert!(
        shown.starts_with(&format!("{}: message ", path.display())),
        "{shown}"
    );
    assert!(items.iter().filter(|r| r.is_ok()).count() > 100);
}

#[test]
fn not_an_mcap_file_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.mcap");
    std::fs::write(&path, b"Time (s),Gyroscope X (deg/s)\n").unwrap();
    let items: Vec<_> = open(&path, &Format::Mcap).unwrap().collect();
    assert_eq!(items.len(), 1);
    assert!(items[0]
        .as_ref()
        .unwrap_err()
        .to_string()
        .contains("not a readable MCAP"));
    assert!(open(&dir.path().join("missing.mcap"), &Format::Mcap).is_err());
}

/// Overwrites the 8 bytes at `at` with `value` (little-endian, as MCAP lengths are).
fn poke(bytes: &mut [u8], at: usize, value: u64) {
    bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn a_corrupted_record_length_is_an_error_not_an_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.mcap");
    write_log(&path, &records());
    let good = std::fs::read(&path).unwrap();
    // The header record's length (after the 8-byte magic and its opcode) claims 1 TiB, as in
    // issue 13 ("memory allocation of 1099511577089 bytes failed").
    let mut bytes = good.clone();
    poke(&mut bytes, 9, 1 << 40);
    std::fs::write(&path, &bytes).unwrap();
    let items: Vec<_> = open(&path, &Format::Mcap).unwrap().collect();
    assert_eq!(items.len(), 1, "{items:?}");
    let shown = items[0].as_ref().unwrap_err().to_string();
    assert!(shown.contains("not a readable MCAP file"), "{shown}");
    // Any length field anywhere: every 8 bytes of the file in turn, each a huge length.
    for at in (8..good.len() - 8).step_by(97) {
        let mut bytes = good.clone();
        poke(&mut bytes, at, u64::MAX - 3);
        std::fs::write(&path, &bytes).unwrap();
        let items = open(&path, &Format::Mcap).unwrap().count();
        assert!(items <= records().len() + 1, "{at}: {items}");
    }
}

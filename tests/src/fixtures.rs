//! Small inputs the tests make themselves.

use std::collections::BTreeMap;

/// A small log written as the logger writes it: JSON messages with `shmfusion.*` schemas, one
/// channel per payload type plus a fused channel, in chunks compressed with `compression`:
/// 60 IMU samples (5 ms apart), 15 magnetometer samples and 3 GNSS fixes.
pub fn small_mcap_log(compression: Option<mcap::Compression>) -> Vec<u8> {
    use shm_types::{GnssFix, Header, ImuSample, MagSample};
    let mut out = std::io::Cursor::new(Vec::new());
    let mut writer = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(2048))
        .create(&mut out)
        .unwrap();
    let channel = |writer: &mut mcap::Writer<_>, schema: &str, topic: &str| {
        let s = writer.add_schema(schema, "jsonschema", b"{}").unwrap();
        writer
            .add_channel(s, topic, "json", &BTreeMap::new())
            .unwrap()
    };
    let imu = channel(&mut writer, "shmfusion.ImuSample", "/imu/imu");
    let mag = channel(
        &mut writer,
        "shmfusion.MagSample",
        "/magnetometer/magnetometer",
    );
    let gnss = channel(&mut writer, "shmfusion.GnssFix", "/gnss/gnss");
    let fused = channel(&mut writer, "shmfusion.FusedState", "/fused/complementary");
    let header = |seq: u64, t: u64| Header {
        seq,
        sample_ns: t,
        publish_ns: t + 1000,
        source_id: 7,
        reserved: 0,
    };
    for i in 0..60u64 {
        let t = 1_000_000_000 + i * 5_000_000;
        let write = |writer: &mut mcap::Writer<_>, channel: u16, data: Vec<u8>| {
            let message = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: t,
                publish_time: t,
            };
            writer.write_to_known_channel(&message, &data).unwrap();
        };
        let sample = ImuSample {
            header: header(i, t),
            specific_force_m_s2: [0.1, -0.2, 9.8],
            angular_rate_rad_s: [1e-3, 2e-3, -3e-3],
            temperature_c: f64::NAN,
        };
        write(&mut writer, imu, serde_json::to_vec(&sample).unwrap());
        if i % 4 == 0 {
            let sample = MagSample {
                header: header(i / 4, t + 1),
                field_ut: [20.0, -1.0, -40.0],
            };
            write(&mut writer, mag, serde_json::to_vec(&sample).unwrap());
        }
        if i % 20 == 0 {
            let fix = GnssFix {
                header: header(i / 20, t + 2),
                latitude_rad: 0.84,
                longitude_rad: 0.53,
                height_m: 170.0,
                fix_kind: 2,
                satellites: 9,
                ..Default::default()
            };
            write(&mut writer, gnss, serde_json::to_vec(&fix).unwrap());
            write(&mut writer, fused, b"{}".to_vec());
        }
    }
    writer.finish().unwrap();
    drop(writer);
    out.into_inner()
}

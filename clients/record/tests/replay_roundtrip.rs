//! A log written with these records reads back, through `shmfusion-formats`' MCAP reader (what
//! `shmfusion replay` and replay drivers use), as the very samples that were logged: the
//! readable form loses nothing but the padding (and a NaN's sign: it comes back as NaN).

use std::collections::BTreeMap;

use mcap::records::MessageHeader;
use shm_types::AnySample;
use shm_types::PublishedChannel;
use shm_types::{FixKind, GnssFix, Header, ImuSample, RangeSample, SensorKind};
use shmfusion_formats::{open, Format, SensorSample};
use shmfusion_record::{outputs, Encoder, UnixClock};

fn header(seq: u64) -> Header {
    Header {
        seq,
        sample_ns: 1_000_000_000 + seq * 5_000_000,
        publish_ns: 1_000_000_000 + seq * 5_000_000 + 12_345,
        source_id: 77,
        reserved: 0,
    }
}

fn channel(channel: shm_types::Channel, owner: &str) -> PublishedChannel {
    PublishedChannel {
        channel,
        owner: owner.to_string(),
        process: owner.to_string(),
        rate_hz: 200.0,
        imported_from: None,
    }
}

#[test]
fn logged_sensor_samples_read_back_exactly() {
    let samples = vec![
        (
            0,
            AnySample::Sensor(SensorSample::Imu(ImuSample {
                header: header(0),
                specific_force_m_s2: [0.1, -0.0, 9.80665 + f64::EPSILON],
                angular_rate_rad_s: [1e-300, 1.0 / 3.0, std::f64::consts::PI],
                temperature_c: f64::NAN,
            })),
        ),
        (
            1,
            AnySample::Sensor(SensorSample::Ultrasonic(RangeSample {
                header: header(1),
                echo_count: 5831,
                counter_period_s: 1e-6,
                speed_of_sound_m_s: 343.2,
                distance_m: 1.0005,
                valid: true,
                reserved: [0; 7],
            })),
        ),
        (
            2,
            AnySample::Sensor(SensorSample::Gnss(GnssFix {
                header: header(2),
                latitude_rad: 0.8763,
                longitude_rad: 0.5288,
                height_m: 183.3,
                velocity_ned_m_s: [0.1, 0.2, f64::NAN],
                horizontal_accuracy_m: 6.3,
                vertical_accuracy_m: 6.3,
                speed_accuracy_m_s: 0.09,
                fix_kind: FixKind::Differential as u32,
                satellites: 9,
            })),
        ),
    ];
    let published = [
        channel(shm_types::Channel::Sensor(SensorKind::Imu), "imu"),
        channel(
            shm_types::Channel::Sensor(SensorKind::Ultrasonic),
            "ultrasonic",
        ),
        channel(shm_types::Channel::Sensor(SensorKind::Gnss), "gnss"),
    ];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.mcap");
    let mut writer = mcap::WriteOptions::new()
        .create(std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap(),
        ))
        .unwrap();
    let mut ids = Vec::new();
    for p in &published {
        let mut of_channel = Vec::new();
        for o in outputs(p) {
            let schema = writer
                .add_schema(&o.schema.name, &o.schema.encoding, &o.schema.data)
                .unwrap();
            of_channel.push(
                writer
                    .add_channel(schema, &o.topic, &o.message_encoding, &BTreeMap::new())
                    .unwrap(),
            );
        }
        ids.push(of_channel);
    }
    let mut encoder = Encoder::new(UnixClock {
        unix_minus_monotonic_ns: 1_700_000_000_000_000_000,
    });
    for (index, sample) in &samples {
        encoder.encode(sample, &|_| true, &mut |m| {
            let header = MessageHeader {
                channel_id: ids[*index][m.output],
                sequence: sample.header().seq as u32,
                log_time: m.log_time_unix_ns,
                publish_time: m.publish_time_unix_ns,
            };
            writer.write_to_known_channel(&header, m.data).unwrap();
        });
    }
    writer.finish().unwrap();
    drop(writer);

    let read: Vec<SensorSample> = open(&path, &Format::Mcap)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(read.len(), 3, "the well-known messages are not samples");
    let (SensorSample::Imu(imu), AnySample::Sensor(SensorSample::Imu(logged))) =
        (&read[0], &samples[0].1)
    else {
        panic!("{:?}", read[0])
    };
    assert_eq!(imu.header, logged.header);
    assert_eq!(
        imu.specific_force_m_s2.map(f64::to_bits),
        logged.specific_force_m_s2.map(f64::to_bits)
    );
    assert_eq!(imu.angular_rate_rad_s, logged.angular_rate_rad_s);
    assert!(imu.temperature_c.is_nan());
    let (SensorSample::Ultrasonic(range), AnySample::Sensor(SensorSample::Ultrasonic(logged))) =
        (&read[1], &samples[1].1)
    else {
        panic!("{:?}", read[1])
    };
    assert_eq!(range, logged);
    let (SensorSample::Gnss(fix), AnySample::Sensor(SensorSample::Gnss(logged))) =
        (&read[2], &samples[2].1)
    else {
        panic!("{:?}", read[2])
    };
    assert_eq!(fix.fix_kind, FixKind::Differential as u32);
    assert_eq!(fix.latitude_rad, logged.latitude_rad);
    assert_eq!(fix.velocity_ned_m_s[..2], logged.velocity_ned_m_s[..2]);
    assert!(fix.velocity_ned_m_s[2].is_nan());
}

//! The same seed gives byte-identical output; another seed, another output; and each sensor's
//! stream is its own, so changing one sensor leaves the others' samples alone.

use shmfusion_sim::csv::SimCsvWriter;
use shmfusion_sim::{Preset, RigSensor, Scenario, SimRecord, Simulation};

fn rig(magnetometer_hz: f64) -> Vec<RigSensor> {
    [
        ("imu", Preset::Mpu6050, 200.0),
        ("magnetometer", Preset::Hmc5883l, magnetometer_hz),
        ("climate", Preset::Bme280, 10.0),
        ("ultrasonic", Preset::Ma40b8, 10.0),
        ("gnss", Preset::GnssL1, 5.0),
    ]
    .into_iter()
    .map(|(name, preset, rate_hz)| RigSensor {
        name: name.to_string(),
        rate_hz,
        settings: preset.settings(),
    })
    .collect()
}

fn records(seed: u64, magnetometer_hz: f64) -> Vec<SimRecord> {
    Simulation::new(
        Scenario::Manoeuvre.trajectory(1),
        rig(magnetometer_hz),
        seed,
        true,
        20.0,
    )
    .collect()
}

fn csv(records: &[SimRecord]) -> Vec<u8> {
    let mut writer = SimCsvWriter::new(Vec::new()).unwrap();
    for r in records {
        writer.write(r).unwrap();
    }
    writer.finish().unwrap()
}

#[test]
fn the_same_seed_gives_the_same_bytes() {
    let a = csv(&records(7, 50.0));
    let b = csv(&records(7, 50.0));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "same seed, different bytes");
    let c = csv(&records(8, 50.0));
    assert!(a != c, "another seed gave the same bytes");
}

#[test]
fn every_sensor_draws_from_its_own_stream() {
    let imu = |records: Vec<SimRecord>| -> Vec<SimRecord> {
        records.into_iter().filter(|r| r.source == "imu").collect()
    };
    let base = imu(records(7, 50.0));
    let other_magnetometer = imu(records(7, 75.0));
    assert_eq!(base, other_magnetometer);
    assert_ne!(base, imu(records(8, 50.0)));
}

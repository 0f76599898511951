//! GNSS outages and ultrasonic dropouts appear as such in the stream: flagged by `fix_kind` and
//! `valid`, with zeros in the values, never NaN; the rest of the time the values are right.

use nalgebra::Vector3;
use shm_types::FixKind;
use shmfusion_sim::csv::SimCsvWriter;
use shmfusion_sim::environment::target_distance;
use shmfusion_sim::gnss::{geodetic, GnssSettings};
use shmfusion_sim::presets::{gnss_l1, ma40b8};
use shmfusion_sim::ranger::RangerSettings;
use shmfusion_sim::{RigSensor, Scenario, SensorSample, SensorSettings, SimRecord, Simulation};

fn run(gnss: GnssSettings, ranger: RangerSettings, duration_s: f64) -> Vec<SimRecord> {
    let rig = vec![
        RigSensor {
            name: "gnss".into(),
            rate_hz: 5.0,
            settings: SensorSettings::Gnss(gnss),
        },
        RigSensor {
            name: "ultrasonic".into(),
            rate_hz: 10.0,
            settings: SensorSettings::Ultrasonic(ranger),
        },
    ];
    Simulation::new(Scenario::Manoeuvre.trajectory(3), rig, 3, false, duration_s).collect()
}

#[test]
fn a_gnss_outage_is_flagged_and_zeroed() {
    let records = run(gnss_l1(), ma40b8(), 140.0);
    let outage = gnss_l1().outages.unwrap();
    let mut in_outage = 0;
    for r in &records {
        let SensorSample::Gnss(fix) = r.measurement else {
            continue;
        };
        let t = r.t_ns as f64 * 1e-9;
        if outage.contains(t) {
            in_outage += 1;
            assert_eq!(fix.fix_kind, FixKind::None as u32);
            assert_eq!(fix.satellites, 0);
            assert_eq!(
                [fix.latitude_rad, fix.longitude_rad, fix.height_m],
                [0.0; 3]
            );
            assert_eq!(fix.velocity_ned_m_s, [0.0; 3]);
        } else {
            assert_eq!(fix.fix_kind, FixKind::Fix3d as u32, "t = {t}");
            // Within 5σ of the truth.
            let (lat, lon, _) = geodetic(&r.truth.position_m);
            let metres = (fix.latitude_rad - lat).hypot(fix.longitude_rad - lon) * 6.37e6;
            assert!(metres < 5.0 * 6.3 * 2.0, "{metres} m at t = {t}");
        }
    }
    // 10 s at 5 Hz.
    assert_eq!(in_outage, 50);
    let mut out = SimCsvWriter::new(Vec::new()).unwrap();
    for r in &records {
        out.write(r).unwrap();
    }
    let text = String::from_utf8(out.finish().unwrap()).unwrap();
    assert!(!text.to_lowercase().contains("nan") && !text.contains("inf"));
}

#[test]
fn the_gnss_errors_follow_the_budget() {
    let settings = GnssSettings {
        outages: None,
        ..gnss_l1()
    };
    let rig = vec![RigSensor {
        name: "gnss".into(),
        rate_hz: 1.0,
        settings: SensorSettings::Gnss(settings),
    }];
    let records: Vec<_> =
        Simulation::new(Scenario::Static.trajectory(5), rig, 5, false, 40_000.0).collect();
    let (mut north, mut speed) = (0.0, 0.0);
    for r in &records {
        let SensorSample::Gnss(fix) = r.measurement else {
            unreachable!()
        };
        let (lat, _, _) = geodetic(&Vector3::zeros());
        let (lat_1m, _, _) = geodetic(&Vector3::new(0.0, 1.0, 0.0));
        north += ((fix.latitude_rad - lat) / (lat_1m - lat)).powi(2);
        speed += fix.velocity_ned_m_s[0].powi(2);
    }
    let n = records.len() as f64;
    let (north, speed) = ((north / n).sqrt(), (speed / n).sqrt());
    eprintln!("north σ {north:.2} m (6.3), velocity σ {speed:.4} m/s (0.09)");
    // 400 correlation times: the position σ is known to about 5 %.
    assert!((north / 6.3 - 1.0).abs() < 0.15, "{north}");
    assert!((speed / 0.09 - 1.0).abs() < 0.03, "{speed}");
}

#[test]
fn ultrasonic_dropouts_and_range_limits_are_flagged() {
    // The target sways between 1.2 and 1.8 m: a 1.6 m limit cuts the far part off.
    let ranger = RangerSettings {
        max_range_m: 1.6,
        dropout_probability: 0.05,
        ..ma40b8()
    };
    let records = run(gnss_l1(), ranger, 100.0);
    let saturated = (1u64 << ranger.counter_bits) - 1;
    let (mut valid, mut lost, mut beyond) = (0, 0, 0);
    for r in &records {
        let SensorSample::Ultrasonic(range) = r.measurement else {
            continue;
        };
        let truth = target_distance(r.t_ns as f64 * 1e-9);
        assert!(range.distance_m.is_finite());
        if range.valid {
            valid += 1;
            // The ranger assumes 20 °C air; the air drifts ±0.5 °C: < 0.2 % plus the noise.
            assert!(
                (range.distance_m - truth).abs() < 0.002 * truth + 0.01,
                "{} vs {truth}",
                range.distance_m
            );
            assert!(range.echo_count < saturated);
        } else {
            assert_eq!(range.distance_m, 0.0);
            assert_eq!(range.echo_count, saturated);
            if truth > ranger.max_range_m {
                beyond += 1
            } else {
                lost += 1
            }
        }
    }
    let total = valid + lost + beyond;
    assert_eq!(total, 1000);
    assert!(beyond > 100, "{beyond} beyond the range");
    // 5 % of the in-range samples, give or take.
    let in_range = (total - beyond) as f64;
    assert!(
        (lost as f64 / in_range - 0.05).abs() < 0.02,
        "{lost} lost of {in_range}"
    );
}

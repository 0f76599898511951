//! The error-state filter on `shmfusion-sim`'s manoeuvre scenario (60 s: rest, accelerate,
//! turns, an S-curve, a slowing 180° turn, rest) with the simulator's MPU-6050 at 100 Hz and
//! HMC5883L at 20 Hz (random errors on, calibration errors off: the driver's calibration is
//! taken as done).

use nalgebra::Vector3;
use shmfusion_estimators::attitude::wrap_pi;
use shmfusion_estimators::error_state::{ErrorStateEkf, ErrorStateSettings, Rejected};
use shmfusion_sim::{Preset, RigSensor, Scenario, SensorSample, Simulation};

/// Largest roll/pitch error, RMS roll/pitch error and largest yaw error (degrees) after the
/// initial 5 s rest, for one seed.
fn run(seed: u64) -> (f64, f64, f64) {
    let rig = vec![
        RigSensor {
            name: "imu".into(),
            rate_hz: 100.0,
            settings: Preset::Mpu6050.settings(),
        },
        RigSensor {
            name: "mag".into(),
            rate_hz: 20.0,
            settings: Preset::Hmc5883l.settings(),
        },
    ];
    let simulation = Simulation::new(Scenario::Manoeuvre.trajectory(seed), rig, seed, false, 60.0);
    let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
    let (mut max_tilt, mut tilt_squares, mut max_yaw, mut count) = (0.0f64, 0.0, 0.0f64, 0u32);
    for record in simulation {
        match record.measurement {
            SensorSample::Imu(imu) => {
                let accel = Vector3::from(imu.specific_force_m_s2);
                let gyro = Vector3::from(imu.angular_rate_rad_s);
                if record.t_ns == 0 {
                    filter.align(&accel, None).unwrap();
                }
                // The filter now stands at this sample's instant: compare, then step on.
                let truth = record.truth.euler_rad;
                let e = filter.euler();
                if record.truth.t_s >= 5.0 {
                    let roll = wrap_pi(e.roll - truth.x).to_degrees();
                    let pitch = wrap_pi(e.pitch - truth.y).to_degrees();
                    max_tilt = max_tilt.max(roll.abs()).max(pitch.abs());
                    tilt_squares += roll * roll + pitch * pitch;
                    max_yaw = max_yaw.max(wrap_pi(e.yaw - truth.z).to_degrees().abs());
                    count += 1;
                }
                filter.predict(0.01, &gyro, &accel).unwrap();
                // Zero velocity and zero rate at rest (as the engine: the attitude is held
                // there, so the zero-rate update is what learns the gyro bias); gravity on every
                // sample (in motion it may be refused).
                let stationary = filter.is_stationary();
                let updates = [
                    stationary.then(|| filter.update_zero_velocity()),
                    stationary.then(|| filter.update_zero_rate()),
                    Some(filter.update_gravity()),
                ];
                for update in updates.into_iter().flatten() {
                    match update {
                        Ok(_) | Err(Rejected::Gated { .. }) => {}
                        Err(Rejected::NotStationary) if !stationary => {}
                        Err(e) => panic!("update refused: {e}"),
                    }
                }
            }
            SensorSample::Magnetometer(mag) => {
                match filter.update_magnetometer(&Vector3::from(mag.field_ut)) {
                    Ok(_) | Err(Rejected::Gated { .. }) => {}
                    Err(e) => panic!("magnetometer refused: {e}"),
                }
            }
            _ => unreachable!("the rig has only an IMU and a magnetometer"),
        }
    }
    assert_eq!(filter.status().resets, 0, "{:?}", filter.status());
    let tilt_rms = (tilt_squares / (2.0 * f64::from(count))).sqrt();
    (max_tilt, tilt_rms, max_yaw)
}

#[test]
fn on_the_simulators_manoeuvre_tilt_stays_within_0_3_deg_and_yaw_within_3_deg() {
    for seed in 1..=3 {
        let (max_tilt, tilt_rms, max_yaw) = run(seed);
        println!("seed {seed}: tilt max {max_tilt:.3}° RMS {tilt_rms:.3}°, yaw max {max_yaw:.3}°");
        assert!(max_tilt <= 0.3, "seed {seed}: tilt error {max_tilt}°");
        assert!(max_yaw <= 3.0, "seed {seed}: yaw error {max_yaw}°");
    }
}

//! The LNS on the simulator crate's MPU-6050 (`shmfusion-sim`, preset `mpu6050`: the seed's
//! calibration errors, white noise, Markov bias instability and residual turn-on biases per
//! axis), corrected with the seed's calibration tables as the fusion daemon would, over its
//! built-in `straight` and `manoeuvre` scenarios. Each starts with 5 s at rest; the position
//! error is that of the displacement over the first 10 s of motion, against the seed's 0.012·t²
//! (1.2 m) straight and 0.022·t² (2.2 m) manoeuvring (L6276).

use nalgebra::Vector3;
use shmfusion_estimators::calibration::seed;
use shmfusion_estimators::lns::model::Kinematics;
use shmfusion_estimators::lns::{LnsFilter, LnsSettings};
use shmfusion_sim::{Preset, Scenario, SensorSample, SimSensor};

const RATE_HZ: f64 = 100.0;
const REST_S: f64 = 5.0;
const MOTION_S: f64 = 10.0;

/// The position error after 10 s of motion and the worst roll/pitch error (rad) while moving.
fn run(scenario: Scenario, seed_number: u64, kinematics: Kinematics) -> (f64, f64) {
    let trajectory = scenario.trajectory(1);
    let mut imu = SimSensor::new(Preset::Mpu6050.settings(), "imu", seed_number, true);
    let (accel_model, gyro_model) = (seed::accel_mpu6050(), seed::gyro_mpu6050());
    let mut lns = LnsFilter::new(LnsSettings {
        kinematics,
        initial_heading_rad: trajectory.truth(0.0).euler_rad.z,
        ..Default::default()
    });
    let dt = 1.0 / RATE_HZ;
    let steps = ((REST_S + MOTION_S) * RATE_HZ).round() as usize;
    let mut start = None;
    let mut worst_tilt: f64 = 0.0;
    for i in 0..=steps {
        let t = i as f64 * dt;
        let truth = trajectory.truth(t);
        let SensorSample::Imu(sample) = imu.sample(&truth, dt) else {
            unreachable!("an IMU preset gives IMU samples")
        };
        let f = accel_model.correct(
            &Vector3::from(sample.specific_force_m_s2),
            &Vector3::zeros(),
        );
        let w = gyro_model.correct(&Vector3::from(sample.angular_rate_rad_s), &f);
        let result = if i == 0 {
            lns.update_imu(&f, &w)
        } else {
            lns.step(dt, &f, &w)
        };
        result.expect("every simulated sample is accepted");
        if i == (REST_S * RATE_HZ) as usize {
            start = Some((lns.odometry().position_en_m, truth.position_m.xy()));
        }
        if t > REST_S {
            let (roll, pitch, _) = lns.euler().expect("initialised at rest");
            worst_tilt = worst_tilt
                .max((roll - truth.euler_rad.x).abs())
                .max((pitch - truth.euler_rad.y).abs());
        }
    }
    assert_eq!(lns.status().resets, 0);
    let (lns_start, true_start) = start.expect("the rest ends inside the run");
    let end = trajectory.truth(steps as f64 * dt).position_m.xy();
    let moved = lns.odometry().position_en_m - lns_start;
    ((moved - (end - true_start)).norm(), worst_tilt)
}

fn worst(scenario: Scenario, kinematics: Kinematics) -> (f64, f64) {
    (1..=3)
        .map(|seed_number| run(scenario, seed_number, kinematics))
        .fold((0.0, 0.0), |w, r| (w.0.max(r.0), w.1.max(r.1)))
}

#[test]
fn straight_scenario_within_1_2_m() {
    for kinematics in [Kinematics::Seed, Kinematics::Exact] {
        let (error, tilt) = worst(Scenario::Straight, kinematics);
        eprintln!(
            "sim straight {kinematics:?}: {error:.3} m, tilt {:.3}°",
            tilt.to_degrees()
        );
        assert!(error <= 1.2, "{kinematics:?}: position error {error} m");
    }
}

#[test]
fn manoeuvre_scenario_within_2_2_m() {
    for kinematics in [Kinematics::Seed, Kinematics::Exact] {
        let (error, tilt) = worst(Scenario::Manoeuvre, kinematics);
        eprintln!(
            "sim manoeuvre {kinematics:?}: {error:.3} m, tilt {:.3}°",
            tilt.to_degrees()
        );
        assert!(error <= 2.2, "{kinematics:?}: position error {error} m");
    }
}

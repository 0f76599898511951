//! Accuracy of the error-state filter on simulated MPU-6050-grade data (tests/support).

mod support;

use shmfusion_estimators::attitude::wrap_pi;
use shmfusion_estimators::error_state::{ErrorStateEkf, ErrorStateSettings, Rejected, VELOCITY};
use support::{Mpu6050, Noise, Stop, Trajectory};

const RATE_HZ: f64 = 100.0;

/// What a run measured.
#[derive(Debug, Default)]
struct Errors {
    max_tilt_deg: f64,
    max_tilt_at_s: f64,
    max_yaw_deg: f64,
    /// Sums of squared errors (roll and pitch together), rad².
    tilt_square_sum: f64,
    yaw_square_sum: f64,
    attitude_count: u64,
    position_square_sum: f64,
    position_count: u64,
    max_position_m: f64,
    gnss_nis_sum: f64,
    gnss_updates: u64,
    gated_rest_updates: u64,
    resets: u32,
    /// Sum of the velocity error's normalised squares (NEES, 3 degrees of freedom).
    velocity_nees_sum: f64,
}

impl Errors {
    /// RMS of roll and pitch errors together, degrees.
    fn tilt_rms_deg(&self) -> f64 {
        (self.tilt_square_sum / (2 * self.attitude_count) as f64)
            .sqrt()
            .to_degrees()
    }

    fn yaw_rms_deg(&self) -> f64 {
        (self.yaw_square_sum / self.attitude_count as f64)
            .sqrt()
            .to_degrees()
    }

    fn position_rms_m(&self) -> f64 {
        (self.position_square_sum / self.position_count as f64).sqrt()
    }
}

struct Scenario {
    duration_s: f64,
    initial_rest_s: f64,
    stops: Vec<Stop>,
    magnetometer_every: usize,
    /// GNSS every this many IMU steps (None: no GNSS).
    gnss_every: Option<usize>,
    seed: u64,
}

/// Runs the filter over the scenario: align from the first sample, then predict every IMU step,
/// ZUPT, zero-rate and gravity updates whenever stationary, magnetometer and GNSS at their rates. Errors
/// are taken after the initial rest (the alignment phase).
fn run(scenario: &Scenario) -> Errors {
    let trajectory = Trajectory::new(scenario.initial_rest_s, &scenario.stops);
    let mut imu = Mpu6050::calibrated();
    let mut noise = Noise::new(scenario.seed);
    let mut gnss_error = nalgebra::Vector3::zeros();
    let dt = 1.0 / RATE_HZ;
    let steps = (scenario.duration_s * RATE_HZ) as usize;
    let mut filter = ErrorStateEkf::new(ErrorStateSettings::default());
    let mut errors = Errors::default();
    let mut truth = trajectory.truth(0.0);
    for k in 0..steps {
        let next = trajectory.truth((k + 1) as f64 * dt);
        let (gyro, accel) = imu.sample(k as f64 * dt, &truth, &next, dt, &mut noise);
        truth = next;
        if k == 0 {
            let field = support::magnetometer(&truth, &mut noise);
            filter.align(&accel, Some(&field)).unwrap();
        }
        filter.predict(dt, &gyro, &accel).unwrap();
        let stationary = filter.is_stationary();
        // Gated rest updates are the gate's job (the detector can call the first instants of a
        // start "still"); they are counted, anything else fails the test. The gravity update
        // runs on every sample, as the engine runs it: in motion it may refuse a specific force
        // far from g.
        if stationary {
            match filter.update_zero_velocity() {
                Ok(_) => {}
                Err(Rejected::Gated { .. }) => errors.gated_rest_updates += 1,
                Err(e) => panic!("rest update refused: {e}"),
            }
            // As the engine does: the attitude is held at rest, so the gyro bias is learnt
            // from the zero-rate update, not from the drift it would otherwise cause.
            match filter.update_zero_rate() {
                Ok(_) => {}
                Err(Rejected::Gated { .. }) => errors.gated_rest_updates += 1,
                Err(e) => panic!("zero-rate update refused: {e}"),
            }
        }
        match filter.update_gravity() {
            Ok(_) => {}
            Err(Rejected::Gated { .. }) if stationary => errors.gated_rest_updates += 1,
            Err(Rejected::Gated { .. } | Rejected::NotStationary) if !stationary => {}
            Err(e) => panic!("gravity update refused: {e}"),
        }
        if k % scenario.magnetometer_every == 0 {
            let field = support::magnetometer(&truth, &mut noise);
            match filter.update_magnetometer(&field) {
                Ok(_) | Err(Rejected::Gated { .. }) => {}
                Err(e) => panic!("magnetometer refused: {e}"),
            }
        }
        if let Some(every) = scenario.gnss_every {
            if k % every == 0 {
                let (p, v) = support::gnss(&truth, &mut noise, &mut gnss_error, every as f64 * dt);
                match filter.update_gnss(&p, Some(&v)) {
                    Ok(update) if !update.adopted => {
                        errors.gnss_nis_sum += update.nis;
                        errors.gnss_updates += 1;
                    }
                    Ok(_) | Err(Rejected::Gated { .. }) => {}
                    Err(e) => panic!("GNSS refused: {e}"),
                }
            }
        }
        let t = (k + 1) as f64 * dt;
        if t < scenario.initial_rest_s {
            continue;
        }
        let (roll, pitch, yaw) = truth.attitude.euler_angles();
        let e = filter.euler();
        let tilt = wrap_pi(e.roll - roll)
            .abs()
            .max(wrap_pi(e.pitch - pitch).abs());
        if tilt.to_degrees() > errors.max_tilt_deg {
            errors.max_tilt_deg = tilt.to_degrees();
            errors.max_tilt_at_s = t;
        }
        let yaw_error = wrap_pi(e.yaw - yaw);
        errors.max_yaw_deg = errors.max_yaw_deg.max(yaw_error.abs().to_degrees());
        errors.tilt_square_sum += wrap_pi(e.roll - roll).powi(2) + wrap_pi(e.pitch - pitch).powi(2);
        errors.yaw_square_sum += yaw_error.powi(2);
        errors.attitude_count += 1;
        if scenario.gnss_every.is_some() {
            let d = (filter.position() - truth.position).norm();
            errors.position_square_sum += d * d;
            errors.position_count += 1;
            errors.max_position_m = errors.max_position_m.max(d);
            let v = filter.velocity() - truth.velocity;
            let p = filter
                .covariance()
                .fixed_view::<3, 3>(VELOCITY, VELOCITY)
                .into_owned();
            if let Some(inverse) = p.try_inverse() {
                errors.velocity_nees_sum += (v.transpose() * inverse * v)[(0, 0)];
            }
        }
    }
    errors.resets = filter.status().resets;
    assert!(filter.velocity().iter().all(|v| v.is_finite()));
    errors
}

/// The 60 s drive: 5 s at rest, then the figure of eight with two 3 s stops.
fn sixty_second_drive(seed: u64) -> Scenario {
    Scenario {
        duration_s: 60.0,
        initial_rest_s: 5.0,
        stops: vec![
            Stop {
                start_s: 25.0,
                hold_s: 3.0,
            },
            Stop {
                start_s: 45.0,
                hold_s: 3.0,
            },
        ],
        magnetometer_every: 5,
        gnss_every: None,
        seed,
    }
}

/// Roll/pitch ≤ 0.3° and yaw ≤ 3° (RMS over the drive after the initial rest), on four noise
/// seeds. The largest tilt error is reported but bounded only at 0.6°: while the robot stands
/// still, a horizontal accelerometer bias is indistinguishable from tilt, so the simulated
/// 2–3 mg residual bias becomes a tilt error of b/g ≈ 0.15° that doubles when the heading
/// reverses, until stops at other headings (or GNSS) separate the two.
#[test]
fn attitude_over_60_s_with_magnetometer_stays_within_0_3_deg_tilt_and_3_deg_yaw() {
    for seed in 1..=4 {
        let errors = run(&sixty_second_drive(seed));
        println!(
            "seed {seed}: tilt RMS {:.3}° max {:.3}° at {:.1} s, yaw RMS {:.3}° max {:.3}°",
            errors.tilt_rms_deg(),
            errors.max_tilt_deg,
            errors.max_tilt_at_s,
            errors.yaw_rms_deg(),
            errors.max_yaw_deg
        );
        assert!(errors.tilt_rms_deg() <= 0.3, "{errors:?}");
        assert!(errors.max_tilt_deg <= 0.6, "{errors:?}");
        assert!(errors.max_yaw_deg <= 3.0, "{errors:?}");
        assert_eq!(errors.resets, 0);
    }
}

#[test]
fn position_over_10_min_with_5_hz_gnss_stays_within_3_m_rms_and_is_consistent() {
    let errors = run(&Scenario {
        duration_s: 600.0,
        initial_rest_s: 5.0,
        stops: vec![Stop {
            start_s: 300.0,
            hold_s: 5.0,
        }],
        magnetometer_every: 10,
        gnss_every: Some((RATE_HZ / 5.0) as usize),
        seed: 2,
    });
    let mean_nis = errors.gnss_nis_sum / errors.gnss_updates as f64;
    let mean_nees = errors.velocity_nees_sum / errors.position_count as f64;
    println!(
        "position RMS {:.2} m max {:.2} m, tilt RMS {:.3}° max {:.3}°, yaw RMS {:.3}° max {:.3}°, \
         mean GNSS NIS {mean_nis:.2} over {} updates, mean velocity NEES {mean_nees:.2}",
        errors.position_rms_m(),
        errors.max_position_m,
        errors.tilt_rms_deg(),
        errors.max_tilt_deg,
        errors.yaw_rms_deg(),
        errors.max_yaw_deg,
        errors.gnss_updates
    );
    assert!(errors.position_rms_m() <= 3.0, "{errors:?}");
    assert!(errors.tilt_rms_deg() <= 0.3, "{errors:?}");
    assert!(errors.max_yaw_deg <= 3.0, "{errors:?}");
    // A consistent filter's NIS averages the measurement's dimension (6).
    // With the receiver's correlated error modelled (a Markov state, `error_state/gnss.rs`):
    // as independent 6.3 m fixes the NIS was 13 and the filter reset itself 24 times.
    assert!((5.0..7.0).contains(&mean_nis), "mean NIS {mean_nis}");
    // And the velocity error is as large as the filter believes: its NEES averages the state's
    // dimension, 3 (within a factor of two either way: one seed, correlated samples).
    assert!(
        (1.5..6.0).contains(&mean_nees),
        "mean velocity NEES {mean_nees}"
    );
    assert_eq!(errors.resets, 0);
}

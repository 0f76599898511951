//! The simulator's samples as engine samples for the in-process tests, at the simulation's own
//! time (the daemon's conversion, `shmfusion_fusion::samples`, sits above this crate).

use nalgebra::Vector3;
use shm_types::FixKind;
use shmfusion_estimators::engine::{GnssSample, ImuSample, OdometrySample, Sample};
use shmfusion_sim::{Preset, RigSensor, Scenario, SensorSample, Simulation, Trajectory};

/// The simulator's MPU-6050 at 200 Hz and one `other` sensor (name, rate, preset) on `scenario`
/// of `seed` for `duration_s` at gravity `gravity_m_s2`: the trajectory (the truth) and the
/// records as engine samples in time order (the kinds [`engine_sample`] feeds).
pub fn imu_with(
    (name, rate_hz, preset): (&str, f64, Preset),
    scenario: Scenario,
    seed: u64,
    duration_s: f64,
    gravity_m_s2: f64,
) -> (Trajectory, impl Iterator<Item = Sample>) {
    let rig = vec![
        RigSensor {
            name: "imu".into(),
            rate_hz: 200.0,
            settings: Preset::Mpu6050.settings(),
        },
        RigSensor {
            name: name.into(),
            rate_hz,
            settings: preset.settings(),
        },
    ];
    let trajectory = scenario.trajectory(seed).with_gravity(gravity_m_s2);
    let simulation = Simulation::new(trajectory.clone(), rig, seed, false, duration_s);
    let samples = simulation
        .filter_map(|record| engine_sample(record.t_ns as f64 * 1e-9, &record.measurement));
    (trajectory, samples)
}

/// The engine sample of `measurement` at `t_s`; `None` for the kinds these tests do not feed.
pub fn engine_sample(t_s: f64, measurement: &SensorSample) -> Option<Sample> {
    match measurement {
        SensorSample::Imu(imu) => Some(Sample::Imu(ImuSample {
            t_s,
            specific_force: Vector3::from(imu.specific_force_m_s2),
            angular_rate: Vector3::from(imu.angular_rate_rad_s),
            temperature_c: imu.temperature_c,
        })),
        SensorSample::Gnss(fix) => Some(Sample::Gnss(GnssSample {
            t_s,
            latitude_rad: fix.latitude_rad,
            longitude_rad: fix.longitude_rad,
            height_m: fix.height_m,
            velocity_ned_m_s: Vector3::from(fix.velocity_ned_m_s),
            horizontal_accuracy_m: fix.horizontal_accuracy_m,
            vertical_accuracy_m: fix.vertical_accuracy_m,
            speed_accuracy_m_s: fix.speed_accuracy_m_s,
            has_fix: fix.fix_kind != FixKind::None as u32,
        })),
        SensorSample::Odometry(o) => Some(Sample::Odometry(OdometrySample {
            t_s,
            left_speed_m_s: o.left_speed_m_s,
            right_speed_m_s: o.right_speed_m_s,
            forward_speed_m_s: o.forward_speed_m_s,
            yaw_rate_rad_s: o.yaw_rate_rad_s,
        })),
        _ => None,
    }
}

/// `run` on every case, each on its own thread (the runs are independent), with its case.
pub fn run_all<R: Send>(
    cases: &[(Scenario, u64)],
    run: fn(Scenario, u64) -> R,
) -> Vec<(Scenario, u64, R)> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = cases
            .iter()
            .map(|&(scenario, seed)| scope.spawn(move || (scenario, seed, run(scenario, seed))))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

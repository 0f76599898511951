//! Dead reckoning on the IMU and the wheels, no GNSS and no magnetometer (issue 16's done-when):
//! after 300 s of the simulator's `straight` and `manoeuvre` drives, the error-state filter is
//! within 5 m of the truth and the ground LNS within 10 m. The simulator's MPU-6050 at 200 Hz
//! and `encoders` at 50 Hz (the default pipeline's rates) go through the engine, as in
//! `shmfusion eval`; the filters are the configuration's defaults.
//!
//! Nothing observes the heading here, so the position error is mostly the heading error the
//! gyro's vertical bias integrates between rests, times the distance (about 600 m on
//! `straight`). Straight seed 3 ended 17 m off before the heading stopped jumping at rests
//! and the velocity followed the wheels (`error_state/kalman.rs`, `Gain`).

mod sim_samples;

use shmfusion_estimators::engine::{Engine, EngineSettings, EstimatorSpec, Method, Output};
use shmfusion_estimators::error_state::ErrorStateSettings;
use shmfusion_estimators::lns::ground::GroundLnsSettings;
use shmfusion_estimators::lns::LnsModel;
use shmfusion_sim::{Preset, Scenario};

const DURATION_S: f64 = 300.0;
/// The configuration's default site (50.21° N, 180 m) has about this gravity; the simulator
/// and the filters share it.
const GRAVITY_M_S2: f64 = 9.8106;
const ERROR_STATE_BOUND_M: f64 = 5.0;
const LNS_BOUND_M: f64 = 10.0;

fn engine() -> Engine {
    let base = ErrorStateSettings {
        gravity_m_s2: GRAVITY_M_S2,
        ..Default::default()
    };
    let spec = |name: &str, method| EstimatorSpec {
        name: name.into(),
        rate_hz: 10.0,
        method,
    };
    let settings = EngineSettings {
        estimators: vec![
            spec(
                "lns",
                Method::Lns(LnsModel::Ground(
                    GroundLnsSettings::default().filter_settings(base),
                )),
            ),
            spec("error_state", Method::ErrorState(base)),
        ],
        ..Default::default()
    };
    Engine::new(&settings).expect("valid engine settings")
}

/// Horizontal and vertical position error (m) of each estimator (lns, error_state) at its last
/// output, and whether any of its outputs came after a divergence reset.
fn run(scenario: Scenario, seed: u64) -> [(f64, bool); 2] {
    let (trajectory, samples) = sim_samples::imu_with(
        ("odometry", 50.0, Preset::Encoders),
        scenario,
        seed,
        DURATION_S,
        GRAVITY_M_S2,
    );
    let mut engine = engine();
    let mut last: [Option<Output>; 2] = [None; 2];
    let mut reset = [false; 2];
    let mut out = Vec::new();
    let mut collect = |out: &mut Vec<Output>| {
        for o in out.drain(..) {
            reset[o.estimator] |= o.estimate.diverged_reset;
            last[o.estimator] = Some(o);
        }
    };
    let mut last_t: Option<f64> = None;
    for sample in samples {
        let t_s = sample.t_s();
        // Every tick sees exactly the samples up to its time (the daemon's and eval's rule).
        if let Some(previous) = last_t.filter(|&previous| t_s > previous) {
            engine.advance_to(previous, &mut out);
            collect(&mut out);
        }
        last_t = Some(t_s);
        engine.push(sample);
    }
    engine.advance_to(last_t.expect("the simulation has records"), &mut out);
    collect(&mut out);
    std::array::from_fn(|i| {
        let output = last[i].expect("every estimator put out something");
        let t_s = output.estimate.t_s;
        assert!(t_s > DURATION_S - 0.5, "estimator {i} stopped at {t_s} s");
        let position = output.estimate.position.expect("both estimate a position");
        let error = (position - trajectory.truth(t_s).position_m).norm();
        (error, reset[i])
    })
}

#[test]
fn imu_and_wheels_stay_within_5_m_error_state_and_10_m_lns_after_300_s() {
    // Straight seed 3 is the one that ended 17 m off, 16 the worst of the first sixteen after
    // the velocity fix; manoeuvre seed 4 was the worst turn. A run takes about a second.
    let cases: Vec<(Scenario, u64)> = [1, 2, 3, 4, 5, 16]
        .map(|seed| (Scenario::Straight, seed))
        .into_iter()
        .chain([1, 2, 3, 4].map(|seed| (Scenario::Manoeuvre, seed)))
        .collect();
    let results = sim_samples::run_all(&cases, run);
    for (scenario, seed, [(lns, lns_reset), (error_state, es_reset)]) in results {
        let name = scenario.name();
        eprintln!("{name} seed {seed}: lns {lns:.2} m, error_state {error_state:.2} m");
        assert!(!lns_reset && !es_reset, "{name} seed {seed}: a reset");
        assert!(
            error_state <= ERROR_STATE_BOUND_M,
            "{name} seed {seed}: error_state {error_state:.2} m off after {DURATION_S} s"
        );
        assert!(
            lns <= LNS_BOUND_M,
            "{name} seed {seed}: lns {lns:.2} m off after {DURATION_S} s"
        );
    }
}

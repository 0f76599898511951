//! GNSS must not make the error-state filter's tilt worse (issue 12's done-when: with GNSS,
//! pitch RMS ≤ 1.5× its figure without). The simulator's MPU-6050 at 200 Hz and `gnss-l1`
//! receiver at 5 Hz (6.3 m position error correlated over 100 s, 0.09 m/s velocity noise, an
//! outage at 120 s) drive two engines with the configuration's default filter over the same
//! records, one fed the GNSS fixes and one not, as `shmfusion eval` does with
//! config/examples/nav-gnss.toml and nav-imu.toml.
//!
//! Without GNSS (and without a turn) a horizontal accelerometer bias cannot be told from a tilt,
//! so the pitch is off by the true bias over g whatever the filter believes. GNSS sees the
//! difference only weakly on a straight drive (the climb a pitch error adds to a forward
//! acceleration), and the filter moves its pitch by about as much as it believes the bias can be:
//! with a bias prior of 0.05 m/s², ten times the seed calibration's residual that the simulator
//! draws, the median ratio over these seeds was 2.6 on `straight` (worst 8.4), 0.09° against
//! 0.02°. See `InitialSigma::accel_bias_m_s2`, and `error_state/gnss.rs` for why a fix at rest
//! leaves the bias alone.

mod sim_samples;

use shmfusion_estimators::engine::{Engine, EngineSettings, EstimatorSpec, Method, Output, Sample};
use shmfusion_estimators::error_state::ErrorStateSettings;
use shmfusion_sim::{Preset, Scenario, Trajectory};

const DURATION_S: f64 = 300.0;
/// The configuration's default site (50.21° N, 180 m); the simulator and the filter share it.
const GRAVITY_M_S2: f64 = 9.8106;
const SEEDS: std::ops::RangeInclusive<u64> = 1..=8;
/// The done-when: pitch RMS with GNSS at most this many times the figure without, for every
/// seed (and so for the median). The worst of these is straight seed 3, whose true bias happens
/// to be near zero (0.015° without GNSS): 1.65× (0.025°) while the fixes at rest could move the
/// accelerometer bias, 1.30× since (`error_state/gnss.rs`).
const MAX_RATIO: f64 = 1.5;

fn engine() -> Engine {
    let settings = EngineSettings {
        estimators: vec![EstimatorSpec {
            name: "error_state".into(),
            rate_hz: 100.0,
            method: Method::ErrorState(ErrorStateSettings {
                gravity_m_s2: GRAVITY_M_S2,
                ..Default::default()
            }),
        }],
        ..Default::default()
    };
    Engine::new(&settings).expect("valid engine settings")
}

/// One engine and the pitch errors of its outputs.
struct Lane {
    engine: Engine,
    last_t: Option<f64>,
    squared_sum: f64,
    count: usize,
    reset: bool,
}

impl Lane {
    fn new() -> Self {
        Self {
            engine: engine(),
            last_t: None,
            squared_sum: 0.0,
            count: 0,
            reset: false,
        }
    }

    fn score(&mut self, trajectory: &Trajectory, out: &mut Vec<Output>) {
        for o in out.drain(..) {
            let (_, pitch, _) = trajectory.truth(o.estimate.t_s).attitude.euler_angles();
            let error = o.estimate.euler.pitch - pitch;
            self.squared_sum += error * error;
            self.count += 1;
            self.reset |= o.estimate.diverged_reset;
        }
    }

    /// Every tick sees exactly the samples up to its time (the daemon's and eval's rule).
    fn push(&mut self, sample: Sample, trajectory: &Trajectory, out: &mut Vec<Output>) {
        let t_s = sample.t_s();
        if let Some(previous) = self.last_t.filter(|&previous| t_s > previous) {
            self.engine.advance_to(previous, out);
            self.score(trajectory, out);
        }
        self.last_t = Some(t_s);
        self.engine.push(sample);
    }

    fn pitch_rms_deg(&mut self, trajectory: &Trajectory, out: &mut Vec<Output>) -> f64 {
        self.engine
            .advance_to(self.last_t.expect("the simulation has records"), out);
        self.score(trajectory, out);
        assert!(self.count > 0 && !self.reset, "no outputs, or a reset");
        (self.squared_sum / self.count as f64).sqrt().to_degrees()
    }
}

/// Pitch RMS (°) with GNSS and without, over the same IMU records.
fn run(scenario: Scenario, seed: u64) -> (f64, f64) {
    let (trajectory, samples) = sim_samples::imu_with(
        ("gnss", 5.0, Preset::GnssL1),
        scenario,
        seed,
        DURATION_S,
        GRAVITY_M_S2,
    );
    let (mut with_gnss, mut imu_only) = (Lane::new(), Lane::new());
    let mut out = Vec::new();
    for sample in samples {
        if !matches!(sample, Sample::Gnss(_)) {
            imu_only.push(sample, &trajectory, &mut out);
        }
        with_gnss.push(sample, &trajectory, &mut out);
    }
    (
        with_gnss.pitch_rms_deg(&trajectory, &mut out),
        imu_only.pitch_rms_deg(&trajectory, &mut out),
    )
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    (values[(n - 1) / 2] + values[n / 2]) / 2.0
}

#[test]
fn gnss_does_not_make_the_pitch_worse_on_straight_and_manoeuvre_drives() {
    let cases: Vec<(Scenario, u64)> = [Scenario::Straight, Scenario::Manoeuvre]
        .into_iter()
        .flat_map(|scenario| SEEDS.map(move |seed| (scenario, seed)))
        .collect();
    let results = sim_samples::run_all(&cases, run);
    for scenario in [Scenario::Straight, Scenario::Manoeuvre] {
        let name = scenario.name();
        let mut ratios = Vec::new();
        for &(_, seed, (gnss, imu)) in results.iter().filter(|r| r.0 == scenario) {
            let ratio = gnss / imu;
            eprintln!(
                "{name} seed {seed}: pitch RMS {gnss:.4}° with GNSS, {imu:.4}° without: {ratio:.2}"
            );
            assert!(
                ratio <= MAX_RATIO,
                "{name} seed {seed}: pitch RMS {gnss:.4}° with GNSS against {imu:.4}° without"
            );
            ratios.push(ratio);
        }
        eprintln!("{name}: median ratio {:.2}", median(ratios));
    }
}

//! Quaternion error-state extended Kalman filter (ESKF), beyond the dissertation.
//!
//! The filter carries a nominal state (`nominal.rs`: attitude quaternion, ENU velocity and
//! position, gyro and accelerometer biases) driven by the IMU, and the covariance of a
//! 15-element error state (`covariance.rs`) whose attitude part is the **local** (body-frame,
//! right-multiplied) rotation error `q_true = q ⊗ Exp(δθ)`. Aiding measurements
//! (`gnss.rs`, `magnetometer.rs`, `zero_velocity.rs`, `gravity.rs`) estimate the error through
//! one shared Kalman update (`kalman.rs`: NIS gate, Joseph form); the error is injected into
//! the nominal state and the covariance is reset for the new linearisation point (the G
//! matrix, `covariance::reset_after_injection`).
//!
//! Robustness: every input is checked before it reaches the filter (non-finite, out of range or
//! a bad step is refused and leaves the state unchanged); after every step the state and
//! covariance are checked, and a failure resets the filter (see [`ResetCause`]) and counts in
//! [`Status::resets`]. A GNSS receiver or magnetometer whose innovations are gated many times in a
//! row resets the states it measures to its measurement.
//!
//! Use: [`ErrorStateEkf::new`]; [`align`](ErrorStateEkf::align) once at rest (or let the
//! first gravity, magnetometer and GNSS updates initialise their states); then
//! [`predict`](ErrorStateEkf::predict) with every IMU sample, the updates whenever their
//! sensor has a sample, and [`update_zero_velocity`](ErrorStateEkf::update_zero_velocity) /
//! [`update_gravity`](ErrorStateEkf::update_gravity) after any predict (they refuse with
//! [`Rejected::NotStationary`] while the body moves). GNSS fixes go in as ENU metres from the
//! caller's reference point. Read the result through the accessors and [`Status`].

mod covariance;
mod gnss;
mod gravity;
mod ground;
mod kalman;
mod magnetometer;
mod nominal;
mod odometry;
mod rejection;
mod settings;
pub(crate) mod stationarity;
mod zero_rate;
mod zero_velocity;

pub use covariance::{
    CovarianceFault, ErrorCovariance, ErrorVector, ACCEL_BIAS, ATTITUDE, GNSS_BIAS, GYRO_BIAS, N,
    POSITION, REPORTED, VELOCITY,
};
pub use nominal::NominalState;
pub use odometry::OdometryNoise;
pub use rejection::{Aid, Rejected, ResetCause, Status};
pub use settings::{
    AidingNoise, DivergenceLimits, ErrorStateSettings, GateProbability, GravityInMotion,
    GroundConstraints, ImuNoise, InitialSigma, StationaritySettings,
};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::attitude::{euler_rates, quaternion_from_euler, tilt_from_specific_force};
use crate::complementary::Euler;
use covariance::{Transition, ATTITUDE as ATT};
use kalman::{Measurement, UpdateFault};
use rejection::check_vector;
use stationarity::StationarityDetector;

/// Largest |‖f‖ − g| of a specific force accepted for alignment, m/s² (a 5 % margin).
const MAX_ALIGN_DEVIATION_M_S2: f64 = 0.5;

/// An accepted aiding update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// Normalised innovation squared of the measurement (0 when the measurement initialised
    /// its states, which has no innovation).
    pub nis: f64,
    /// The measurement was adopted as the state instead of filtered: it initialised the state
    /// it measures, or ended a run of gated innovations (then it counts as a reset).
    pub adopted: bool,
}

/// The error-state filter. See the module documentation.
#[derive(Debug, Clone)]
pub struct ErrorStateEkf {
    settings: ErrorStateSettings,
    nominal: NominalState,
    covariance: ErrorCovariance,
    detector: StationarityDetector,
    /// The latest accepted raw specific force and rate, for the gravity and zero-rate updates,
    /// and the step they were held over, s.
    last_accel: Option<Vector3<f64>>,
    last_gyro: Option<Vector3<f64>>,
    last_dt_s: f64,
    /// Time since a measurement last observed the heading, s.
    since_heading_aid_s: f64,
    gated_in_a_row: [u32; Aid::ALL.len()],
    status: Status,
}

impl ErrorStateEkf {
    /// A filter at the reference point, at rest, level and facing east, with the initial
    /// uncertainty of `settings`. Call [`align`](Self::align) (or let the first gravity,
    /// magnetometer and GNSS updates initialise their states) before trusting it.
    pub fn new(settings: ErrorStateSettings) -> Self {
        Self {
            nominal: NominalState::default(),
            covariance: covariance::initial_covariance(&settings.initial_sigma),
            detector: StationarityDetector::new(settings.stationarity),
            last_accel: None,
            last_gyro: None,
            last_dt_s: 0.0,
            since_heading_aid_s: f64::INFINITY,
            gated_in_a_row: [0; Aid::ALL.len()],
            status: Status::default(),
            settings,
        }
    }

    pub fn settings(&self) -> &ErrorStateSettings {
        &self.settings
    }

    /// Sets roll and pitch from the specific force `accel` of a body at rest (body FLU, m/s²)
    /// and, when given, the heading from the magnetic field (body, µT). Refused with
    /// [`Rejected::NotStationary`] when the specific force is not about g in size.
    pub fn align(
        &mut self,
        accel: &Vector3<f64>,
        magnetic_field_ut: Option<&Vector3<f64>>,
    ) -> Result<(), Rejected> {
        let limits = self.settings.imu_limits;
        self.refuse_bad(check_vector(
            "specific force",
            accel,
            limits.max_specific_force_m_s2,
        ))?;
        // At rest the specific force is gravity's reaction; anything far from g in size is a
        // body in motion, whose tilt the accelerometer cannot give.
        let force = accel - self.nominal.accel_bias;
        let tilt = tilt_from_specific_force(&force).filter(|_| {
            (force.norm() - self.settings.gravity_m_s2).abs() <= MAX_ALIGN_DEVIATION_M_S2
        });
        let (roll, pitch) = self.refuse_bad(tilt.ok_or(Rejected::NotStationary))?;
        let yaw = match magnetic_field_ut {
            Some(m) => Some(self.magnetic_yaw(m, roll, pitch)?),
            None => None,
        };
        let sigma = self.settings.initial_sigma;
        let keep_yaw = self.euler().yaw;
        self.nominal.attitude = quaternion_from_euler(roll, pitch, yaw.unwrap_or(keep_yaw));
        self.reset_block(
            ATT,
            [
                sigma.tilt_rad.powi(2),
                sigma.tilt_rad.powi(2),
                sigma.yaw_rad.powi(2),
            ],
        );
        self.status.tilt_aligned = true;
        self.status.heading_aligned |= yaw.is_some();
        Ok(())
    }

    /// Advances the filter by one IMU sample held over `dt_s`: `gyro` in rad/s and `accel` (the
    /// specific force) in m/s², both body FLU and uncorrected for bias.
    pub fn predict(
        &mut self,
        dt_s: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
    ) -> Result<(), Rejected> {
        let limits = self.settings.imu_limits;
        let max_s = self.settings.max_step_s;
        // Written so that a NaN step is refused too.
        if !(dt_s > 0.0 && dt_s <= max_s) {
            return self.refuse_bad(Err(Rejected::TimeStep { dt_s, max_s }));
        }
        self.refuse_bad(check_vector(
            "angular rate",
            gyro,
            limits.max_angular_rate_rad_s,
        ))?;
        self.refuse_bad(check_vector(
            "specific force",
            accel,
            limits.max_specific_force_m_s2,
        ))?;

        let previous = self.nominal;
        let imu = self.nominal.correct(gyro, accel);
        let aiding = self.settings.aiding_noise;
        // At rest the body does not turn: the attitude is held rather than turned by the gyro's
        // bias residual and noise (which the zero-rate update reads as bias instead), so its
        // error neither grows nor couples to the gyro bias over the step.
        let hold = self.settings.hold_attitude_at_rest && self.status.stationary;
        let turning = if hold {
            covariance::CorrectedImu {
                angular_rate: Vector3::zeros(),
                ..imu
            }
        } else {
            imu
        };
        let transition = Transition::new(
            dt_s,
            &self.nominal.attitude,
            &turning,
            aiding.gnss_position_correlation_s,
            !hold,
        );
        self.nominal
            .propagate(dt_s, &turning, self.settings.gravity_m_s2);
        // The receiver's error decays toward zero mean between fixes.
        self.nominal.gnss_bias *=
            covariance::markov_decay(dt_s, aiding.gnss_position_correlation_s);
        self.covariance = transition.propagate(&self.covariance);
        let imu_noise = ImuNoise {
            gyro_noise_density: if hold {
                0.0
            } else {
                self.settings.imu_noise.gyro_noise_density
            },
            ..self.settings.imu_noise
        };
        covariance::add_process_noise(
            &mut self.covariance,
            &imu_noise,
            dt_s,
            (aiding.gnss_position_m, aiding.gnss_position_correlation_s),
        );
        covariance::symmetrise(&mut self.covariance);
        let gravity = self.settings.gravity_m_s2;
        let at_rest = self.nominal.attitude.inverse() * Vector3::new(0.0, 0.0, gravity);
        let tilt_sigma = self.covariance[(ATT, ATT)]
            .max(self.covariance[(ATT + 1, ATT + 1)])
            .sqrt();
        let known_tilt = self.status.tilt_aligned.then_some((&at_rest, tilt_sigma));
        let noise = &self.settings.imu_noise;
        self.detector.observe(
            dt_s,
            &imu,
            known_tilt,
            gravity,
            (noise.accel_noise_density, noise.gyro_noise_density),
        );
        self.status.stationary = self.detector.is_stationary();
        self.last_accel = Some(*accel);
        self.last_gyro = Some(*gyro);
        self.last_dt_s = dt_s;
        self.since_heading_aid_s += dt_s;
        self.check_health(previous);
        Ok(())
    }

    /// Body-to-ENU attitude.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.nominal.attitude
    }

    /// Z-Y-X Euler angles of the attitude, rad.
    pub fn euler(&self) -> Euler {
        let (roll, pitch, yaw) = self.nominal.attitude.euler_angles();
        Euler { roll, pitch, yaw }
    }

    /// Velocity in ENU, m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        self.nominal.velocity
    }

    /// Position in ENU from the reference point, m.
    pub fn position(&self) -> Vector3<f64> {
        self.nominal.position
    }

    /// Estimated gyro bias, rad/s.
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.nominal.gyro_bias
    }

    /// Estimated accelerometer bias, m/s².
    pub fn accel_bias(&self) -> Vector3<f64> {
        self.nominal.accel_bias
    }

    /// The whole nominal state.
    pub fn nominal(&self) -> &NominalState {
        &self.nominal
    }

    /// The error-state covariance, in the order of the `covariance` module's table.
    pub fn covariance(&self) -> &ErrorCovariance {
        &self.covariance
    }

    /// Variances in the order of `shm_types::COVARIANCE_STATES`: roll, pitch, yaw (rad², mapped
    /// from the local attitude error through the Euler-rate matrix, first order), velocity,
    /// position, gyro bias, accelerometer bias.
    pub fn covariance_diagonal(&self) -> [f64; REPORTED] {
        let e = self.euler();
        let euler_of = |v: Vector3<f64>| euler_rates(e.roll, e.pitch, &v);
        let jacobian = Matrix3::from_columns(&[
            euler_of(Vector3::x()),
            euler_of(Vector3::y()),
            euler_of(Vector3::z()),
        ]);
        let attitude =
            jacobian * self.covariance.fixed_view::<3, 3>(ATT, ATT) * jacobian.transpose();
        let mut out = [0.0; REPORTED];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = self.covariance[(i, i)];
        }
        for (i, slot) in out.iter_mut().take(3).enumerate() {
            *slot = attitude[(i, i)];
        }
        out
    }

    pub fn status(&self) -> Status {
        self.status
    }

    pub fn is_stationary(&self) -> bool {
        self.status.stationary
    }

    /// Tells the filter that the body moves although its IMU looks still (turning wheels at a
    /// constant speed on a straight line read as rest to an IMU): until the next sample's own
    /// verdict, the attitude is integrated and no rest update applies.
    pub fn overrule_rest(&mut self) {
        self.status.stationary = false;
    }

    /// Whether a magnetometer heading or a GNSS velocity in motion observed the heading within
    /// the settings' `heading_aid_memory_s`.
    pub fn heading_observed(&self) -> bool {
        self.since_heading_aid_s <= self.settings.heading_aid_memory_s
    }

    /// The restriction of updates that cannot see the heading: while nothing observes it, they
    /// may not turn the body or its gyro bias about the vertical (`Gain::level_only`).
    fn level_only(&self) -> Option<Vector3<f64>> {
        (!self.heading_observed()).then(|| self.nominal.attitude.inverse() * Vector3::z())
    }

    /// A measurement just observed the heading.
    fn heading_aided(&mut self) {
        self.since_heading_aid_s = 0.0;
    }

    /// Counts a refused input; passes `result` through.
    fn refuse_bad<T>(&mut self, result: Result<T, Rejected>) -> Result<T, Rejected> {
        if result.is_err() {
            self.status.rejected_inputs += 1;
        }
        result
    }

    /// Applies `measurement` of `aid`. A gated measurement is refused, unless it is the
    /// `max_consecutive_gated`-th in a row and `on_divergence` is given: then it sets the
    /// measured states to the measurement and the filter counts a reset. Zero-velocity and
    /// gravity updates give none: they are inferences of the stationarity detector, and when
    /// they keep failing the gate it is the detector that is wrong (a perfectly smooth cruise
    /// looks like rest to an IMU), not the filter.
    fn correct<const M: usize, F: FnOnce(&mut Self)>(
        &mut self,
        aid: Aid,
        measurement: &Measurement<M>,
        on_divergence: Option<F>,
    ) -> Result<Update, Rejected> {
        let gate = self.settings.gate_probability.threshold(M);
        match kalman::update(&self.covariance, measurement, gate) {
            Ok(correction) => {
                self.gated_in_a_row[aid.index()] = 0;
                let previous = self.nominal;
                self.nominal.inject(&correction.error);
                self.covariance = correction.covariance;
                let dtheta = correction.error.fixed_rows::<3>(ATT).into_owned();
                covariance::reset_after_injection(&mut self.covariance, &dtheta);
                covariance::symmetrise(&mut self.covariance);
                self.check_health(previous);
                Ok(Update {
                    nis: correction.nis,
                    adopted: false,
                })
            }
            Err(UpdateFault::Gated { nis, threshold }) => {
                self.status.gated_updates += 1;
                let in_a_row = &mut self.gated_in_a_row[aid.index()];
                *in_a_row += 1;
                let diverged = *in_a_row >= self.settings.divergence.max_consecutive_gated;
                match on_divergence {
                    Some(adopt) if diverged => {
                        *in_a_row = 0;
                        adopt(self);
                        self.count_reset(ResetCause::Innovations(aid));
                        Ok(Update { nis, adopted: true })
                    }
                    _ => Err(Rejected::Gated {
                        aid,
                        nis,
                        threshold,
                    }),
                }
            }
            Err(UpdateFault::InnovationNotPositiveDefinite) => {
                Err(Rejected::InnovationNotPositiveDefinite { aid })
            }
        }
    }

    /// Clears the covariance rows and columns of the 3-state block at `start` and sets its
    /// variances: the block's states were just set from a measurement, so their old
    /// correlations no longer hold.
    fn reset_block(&mut self, start: usize, variances: [f64; 3]) {
        self.covariance.fixed_rows_mut::<3>(start).fill(0.0);
        self.covariance.fixed_columns_mut::<3>(start).fill(0.0);
        for (i, v) in variances.into_iter().enumerate() {
            self.covariance[(start + i, start + i)] = v;
        }
    }

    /// Checks the state and covariance after a step; on a failure resets the filter to
    /// `previous` (the state before the step) and the initial covariance.
    fn check_health(&mut self, previous: NominalState) {
        let limits = self.settings.divergence;
        let position_sigma_m = (0..3)
            .map(|i| self.covariance[(POSITION + i, POSITION + i)])
            .fold(0.0, f64::max)
            .sqrt();
        let beyond = |v: &Vector3<f64>, limit: f64| v.iter().any(|x| x.abs() > limit);
        let e = self.euler();
        let tilt = e.roll.abs().max(e.pitch.abs());
        let cause = if !self.nominal.is_finite() {
            ResetCause::NonFiniteState
        } else if let Err(fault) = covariance::check(&self.covariance) {
            ResetCause::Covariance(fault)
        } else if position_sigma_m > limits.max_position_sigma_m {
            ResetCause::CovarianceBlowUp { position_sigma_m }
        } else if self.nominal.velocity.norm() > limits.max_speed_m_s {
            ResetCause::Speed {
                speed_m_s: self.nominal.velocity.norm(),
            }
        } else if tilt > limits.max_tilt_rad {
            ResetCause::Tilt
        } else if beyond(&self.nominal.gyro_bias, limits.max_gyro_bias_rad_s) {
            ResetCause::GyroBias
        } else if beyond(&self.nominal.accel_bias, limits.max_accel_bias_m_s2) {
            ResetCause::AccelBias
        } else {
            return;
        };
        self.nominal = if previous.is_finite() {
            previous
        } else {
            self.status.tilt_aligned = false;
            self.status.heading_aligned = false;
            self.status.position_aligned = false;
            NominalState::default()
        };
        // The step before a runaway speed is just below the limit, and would trip it again at
        // once: the velocity is what diverged, so it restarts from rest.
        if matches!(cause, ResetCause::Speed { .. })
            || self.nominal.velocity.norm() > limits.max_speed_m_s
        {
            self.nominal.velocity = Vector3::zeros();
        }
        // Likewise a tilt past the limit: the attitude restarts level, keeping its heading, and
        // the next rest's gravity update levels it.
        if matches!(cause, ResetCause::Tilt) {
            let yaw = self.euler().yaw;
            self.nominal.attitude = quaternion_from_euler(0.0, 0.0, yaw);
            self.nominal.velocity = Vector3::zeros();
            self.status.tilt_aligned = false;
        }
        if beyond(&self.nominal.gyro_bias, limits.max_gyro_bias_rad_s) {
            self.nominal.gyro_bias = Vector3::zeros();
        }
        if beyond(&self.nominal.accel_bias, limits.max_accel_bias_m_s2) {
            self.nominal.accel_bias = Vector3::zeros();
        }
        self.covariance = covariance::initial_covariance(&self.settings.initial_sigma);
        self.count_reset(cause);
    }

    fn count_reset(&mut self, cause: ResetCause) {
        self.status.resets += 1;
        self.status.last_reset = Some(cause);
    }

    /// A measurement Jacobian that picks the 3-state blocks `blocks` (one per 3 rows).
    fn select<const M: usize>(blocks: &[usize]) -> nalgebra::SMatrix<f64, M, N> {
        let mut h = nalgebra::SMatrix::<f64, M, N>::zeros();
        for (row, &start) in blocks.iter().enumerate() {
            for i in 0..3 {
                h[(3 * row + i, start + i)] = 1.0;
            }
        }
        h
    }
}

#[cfg(test)]
mod tests;

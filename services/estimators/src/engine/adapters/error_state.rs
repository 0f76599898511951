//! The quaternion error-state EKF behind the engine's interface: aligned from the first IMU
//! sample (with the magnetometer's heading if a field has arrived), then every IMU sample is a
//! prediction, followed by zero-velocity and zero-angular-rate updates while the body is at rest,
//! a gravity update (at rest, or in moderate motion with wide noise) and, for a ground robot, the
//! non-holonomic constraint; each
//! magnetometer sample updates the heading and each GNSS fix position and velocity, in ENU
//! metres from the first fix; each wheel-odometry sample the body velocity (forward speed,
//! none across or up) and the gyro's vertical bias (`error_state/odometry.rs`).

use nalgebra::Vector3;

use super::imu_steps::ImuSteps;
use crate::engine::estimate::Estimate;
use crate::engine::estimator::{Estimator, Handled};
use crate::engine::sample::{GnssSample, MagSample, OdometrySample, Sample};
use crate::error_state::{ErrorStateEkf, ErrorStateSettings};

/// Wheel odometry older than this says nothing about whether the body moves now, s.
const ODOMETRY_MAX_AGE_S: f64 = 0.1;
/// Wheels turning faster than this (rim speed, m/s) move the body: a few encoder counts per
/// sample of a small robot.
const WHEELS_MOVING_M_S: f64 = 0.01;

/// WGS-84 semi-major axis, m, and first eccentricity squared.
const WGS84_A: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

pub struct ErrorStateAdapter {
    filter: ErrorStateEkf,
    steps: ImuSteps,
    newest_mag: Option<MagSample>,
    /// The newest wheel odometry: turning wheels overrule the IMU's stationarity detector,
    /// which cannot tell a straight drive at constant speed from rest.
    newest_odometry: Option<OdometrySample>,
    /// The first fix: the origin of the ENU frame.
    reference: Option<GnssSample>,
    resets_seen: u32,
    /// The ground robot's LNS: the same filter on the robot's own sensors, the IMU and the
    /// wheels (the dissertation's autonomous mode), reported as kind `lns`.
    imu_only: bool,
}

impl ErrorStateAdapter {
    pub fn new(settings: &ErrorStateSettings) -> Self {
        Self {
            filter: ErrorStateEkf::new(*settings),
            steps: ImuSteps::default(),
            newest_mag: None,
            newest_odometry: None,
            reference: None,
            resets_seen: 0,
            imu_only: false,
        }
    }

    /// The ground robot's LNS (`crate::lns::ground`): `settings` with its ground constraints,
    /// fed the IMU alone.
    pub fn ground_lns(settings: &ErrorStateSettings) -> Self {
        Self {
            imu_only: true,
            ..Self::new(settings)
        }
    }

    fn imu(&mut self, imu: &crate::engine::sample::ImuSample) -> Handled {
        let previous = self.steps.newest().copied();
        let dt = self.steps.step(imu);
        let Some(dt) = dt else {
            let mag = super::newest::field_for(self.newest_mag, imu);
            return match self.filter.align(&imu.specific_force, mag.as_ref()) {
                Ok(()) => Handled::Used,
                Err(_) => {
                    // Not aligned: the next sample tries again.
                    self.steps = ImuSteps::default();
                    Handled::Refused
                }
            };
        };
        // The sample held over the step is the one at its start.
        let held = previous.unwrap_or(*imu);
        if self
            .filter
            .predict(dt, &held.angular_rate, &held.specific_force)
            .is_err()
        {
            return Handled::Refused;
        }
        // A gated or refused update is the filter's decision; the prediction stands. The gravity
        // update runs in motion too (with wide noise, while the specific force is about g).
        let wheels_turn = self.newest_odometry.is_some_and(|o| {
            imu.t_s - o.t_s <= ODOMETRY_MAX_AGE_S
                && o.left_speed_m_s.abs().max(o.right_speed_m_s.abs()) > WHEELS_MOVING_M_S
        });
        if wheels_turn {
            // Also for the next step's attitude hold (`hold_attitude_at_rest`).
            self.filter.overrule_rest();
        }
        if self.filter.is_stationary() {
            let _ = self.filter.update_zero_velocity();
            let _ = self.filter.update_zero_rate();
        }
        let _ = self.filter.update_gravity();
        // A ground robot's constraint (refused, harmlessly, when the settings have none).
        let _ = self.filter.update_non_holonomic();
        Handled::Used
    }

    fn gnss(&mut self, fix: &GnssSample) -> Handled {
        if !fix.has_fix {
            return Handled::Ignored;
        }
        let reference = *self.reference.get_or_insert(*fix);
        let position = enu_from(&reference, fix);
        let v = fix.velocity_ned_m_s;
        let velocity = Vector3::new(v.y, v.x, -v.z);
        match self.filter.update_gnss(&position, Some(&velocity)) {
            Ok(_) => Handled::Used,
            Err(_) => Handled::Refused,
        }
    }
}

/// `fix` in ENU metres from `reference`, on the tangent plane (the meridian and prime-vertical
/// radii of curvature at the reference latitude): good to centimetres over kilometres.
pub fn enu_from(reference: &GnssSample, fix: &GnssSample) -> Vector3<f64> {
    let (sin_lat, cos_lat) = reference.latitude_rad.sin_cos();
    let w = (1.0 - WGS84_E2 * sin_lat * sin_lat).sqrt();
    let prime_vertical = WGS84_A / w;
    let meridian = WGS84_A * (1.0 - WGS84_E2) / (w * w * w);
    Vector3::new(
        (fix.longitude_rad - reference.longitude_rad)
            * (prime_vertical + reference.height_m)
            * cos_lat,
        (fix.latitude_rad - reference.latitude_rad) * (meridian + reference.height_m),
        fix.height_m - reference.height_m,
    )
}

impl Estimator for ErrorStateAdapter {
    fn max_imu_gap_s(&self) -> f64 {
        self.filter.settings().max_step_s
    }

    fn handle(&mut self, sample: &Sample) -> Handled {
        if self.imu_only && !matches!(sample, Sample::Imu(_) | Sample::Odometry(_)) {
            return Handled::Ignored;
        }
        match sample {
            Sample::Imu(imu) => self.imu(imu),
            Sample::Magnetometer(m) => {
                self.newest_mag = Some(*m);
                if self.steps.newest().is_none() {
                    return Handled::Ignored;
                }
                match self.filter.update_magnetometer(&m.field_ut) {
                    Ok(_) => Handled::Used,
                    Err(_) => Handled::Refused,
                }
            }
            Sample::Gnss(fix) => self.gnss(fix),
            Sample::Odometry(odometry) => {
                if self.steps.newest().is_none() {
                    return Handled::Ignored;
                }
                self.newest_odometry = Some(*odometry);
                let update = self
                    .filter
                    .update_odometry(odometry.forward_speed_m_s, Some(odometry.yaw_rate_rad_s));
                Handled::after_update(update.is_ok(), true)
            }
            Sample::Climate(_) | Sample::Ultrasonic(_) => Handled::Ignored,
        }
    }

    fn estimate(&mut self, t_s: f64) -> Option<Estimate> {
        let imu = *self.steps.newest()?;
        let nominal = *self.filter.nominal();
        let euler = self.filter.euler();
        let mut estimate =
            Estimate::attitude_only(t_s, euler, imu.angular_rate - nominal.gyro_bias);
        estimate.attitude = nominal.attitude;
        estimate.acceleration = nominal.attitude * (imu.specific_force - nominal.accel_bias)
            - Vector3::new(0.0, 0.0, self.filter.settings().gravity_m_s2);
        estimate.velocity = Some(nominal.velocity);
        estimate.position = Some(nominal.position);
        estimate.covariance_diagonal = self.filter.covariance_diagonal();
        let resets = self.filter.status().resets;
        estimate.diverged_reset = resets != self.resets_seen;
        self.resets_seen = resets;
        Some(estimate)
    }
}

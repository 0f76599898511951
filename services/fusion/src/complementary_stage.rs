//! The complementary filter as a daemon stage: feeds it the tick's IMU samples with the freshest
//! magnetometer field, and packs its estimate into a [`FusedState`].

use nalgebra::Vector3;
use shm_types::{sensor_status, FixedName, FusedState, ImuSample, MagSample, SensorIndex};
use shmfusion_config::ComplementarySettings as ConfiguredSettings;
use shmfusion_estimators::attitude::{euler_rates, quaternion_from_euler, wrap_pi};
use shmfusion_estimators::complementary::{
    filtered_sigma, ComplementaryFilter, ComplementarySettings, Euler,
};
use shmfusion_estimators::STANDARD_GRAVITY;

/// The longest a state is carried forward past its newest IMU sample; beyond it the IMU is
/// stale and flagged so.
const MAX_EXTRAPOLATION_S: f64 = 0.05;

/// A magnetometer field older than this (relative to the IMU sample) is not used for yaw.
const MAG_MAX_AGE_NS: u64 = 100_000_000;

pub struct ComplementaryStage {
    name: FixedName,
    filter: ComplementaryFilter,
    /// Attitude variance from eq. 5.17 when the noise figures are known.
    attitude_variance: f64,
    newest_imu: Option<ImuSample>,
    newest_mag: Option<MagSample>,
}

impl ComplementaryStage {
    pub fn new(name: &str, configured: &ConfiguredSettings) -> Self {
        let tau_s = configured.tau_s(STANDARD_GRAVITY);
        let attitude_variance = match (configured.accel_vrw, configured.gyro_arw) {
            (Some(v), Some(theta)) => filtered_sigma(tau_s, v, theta, STANDARD_GRAVITY).powi(2),
            _ => -1.0,
        };
        tracing::info!(tau_s, "complementary filter");
        Self {
            name: FixedName::new(name),
            filter: ComplementaryFilter::new(ComplementarySettings {
                tau_s,
                ..Default::default()
            }),
            attitude_variance,
            newest_imu: None,
            newest_mag: None,
        }
    }

    /// Remembers an accepted magnetometer sample.
    pub fn magnetometer(&mut self, sample: &MagSample) {
        if self
            .newest_mag
            .is_none_or(|m| sample.header.sample_ns >= m.header.sample_ns)
        {
            self.newest_mag = Some(*sample);
        }
    }

    /// Runs the filter over the tick's accepted IMU samples, oldest first. Returns the status
    /// bits of what was used; a sample the filter refuses (time going backwards) is counted as
    /// rejected.
    pub fn run(&mut self, imu: &[ImuSample]) -> (u32, u64) {
        let mut used = 0;
        let mut refused = 0;
        for sample in imu {
            let t_ns = sample.header.sample_ns;
            let mag = self
                .newest_mag
                .filter(|m| t_ns.abs_diff(m.header.sample_ns) <= MAG_MAX_AGE_NS)
                .map(|m| Vector3::from(m.field_ut));
            let ok = self.filter.update(
                t_ns as f64 * 1e-9,
                &Vector3::from(sample.specific_force_m_s2),
                &Vector3::from(sample.angular_rate_rad_s),
                mag.as_ref(),
            );
            if ok {
                used |= sensor_status::bit(SensorIndex::Imu, sensor_status::USED);
                if mag.is_some() {
                    used |= sensor_status::bit(SensorIndex::Magnetometer, sensor_status::USED);
                }
                self.newest_imu = Some(*sample);
            } else {
                refused += 1;
            }
        }
        (used, refused)
    }

    /// The estimate at `time_ns` (the tick's deadline), or `None` before the first usable IMU
    /// sample. The filter's angles refer to the newest IMU sample; they are carried forward to
    /// the tick with that sample's rate, so every published state refers to its own tick time
    /// whether or not a sample arrived since the last tick (the two clocks are not in step).
    pub fn state(&self, tick: u64, time_ns: u64, status: u32) -> Option<FusedState> {
        let imu = self.newest_imu?;
        let ahead_s = (time_ns as f64 - imu.header.sample_ns as f64) * 1e-9;
        let ahead_s = ahead_s.clamp(0.0, MAX_EXTRAPOLATION_S);
        let a = self.filter.angles();
        let w = Vector3::from(imu.angular_rate_rad_s);
        let rates = euler_rates(a.roll, a.pitch, &w);
        let a = Euler {
            roll: wrap_pi(a.roll + rates.x * ahead_s),
            pitch: wrap_pi(a.pitch + rates.y * ahead_s),
            yaw: wrap_pi(a.yaw + rates.z * ahead_s),
        };
        let q = quaternion_from_euler(a.roll, a.pitch, a.yaw);
        let f = Vector3::from(imu.specific_force_m_s2);
        let acceleration = q * f - Vector3::new(0.0, 0.0, STANDARD_GRAVITY);
        let mut covariance = [-1.0; shm_types::COVARIANCE_STATES];
        covariance[..3].fill(self.attitude_variance);
        let mut state = FusedState {
            estimator: self.name,
            tick,
            status,
            attitude_wxyz: [q.w, q.i, q.j, q.k],
            roll_rad: a.roll,
            pitch_rad: a.pitch,
            yaw_rad: a.yaw,
            angular_rate_rad_s: imu.angular_rate_rad_s,
            acceleration_m_s2: acceleration.into(),
            covariance_diagonal: covariance,
            ..Default::default()
        };
        state.header.sample_ns = time_ns;
        Some(state)
    }
}

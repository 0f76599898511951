//! What the filter returns when it refuses an input, and the status it reports.

use super::covariance::CovarianceFault;

/// The aiding measurements, for gating counters and reset causes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aid {
    Gnss,
    Magnetometer,
    ZeroVelocity,
    Gravity,
    ZeroRate,
    NonHolonomic,
    Odometry,
    OdometryYawRate,
}

impl Aid {
    pub const ALL: [Aid; 8] = [
        Aid::Gnss,
        Aid::Magnetometer,
        Aid::ZeroVelocity,
        Aid::Gravity,
        Aid::ZeroRate,
        Aid::NonHolonomic,
        Aid::Odometry,
        Aid::OdometryYawRate,
    ];

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

/// An input the filter refused. The state is unchanged by a refused input.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Rejected {
    #[error("{input} is not finite")]
    NonFinite { input: &'static str },
    #[error("{input} = {value} is beyond the plausible limit {limit}")]
    OutOfRange {
        input: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("time step {dt_s} s is not in (0, {max_s}] s")]
    TimeStep { dt_s: f64, max_s: f64 },
    #[error("the body is not stationary; zero-velocity and gravity updates need rest")]
    NotStationary,
    #[error("magnetic field of {norm_ut} µT is outside the plausible {min_ut}–{max_ut} µT")]
    MagneticField {
        norm_ut: f64,
        min_ut: f64,
        max_ut: f64,
    },
    #[error("heading is undefined at pitch {pitch_rad} rad")]
    HeadingUndefined { pitch_rad: f64 },
    #[error("{aid:?} innovation covariance is not positive definite")]
    InnovationNotPositiveDefinite { aid: Aid },
    #[error("{aid:?} innovation gated: NIS {nis} > {threshold}")]
    Gated { aid: Aid, nis: f64, threshold: f64 },
    #[error("{aid:?}: its systematic error {systematic} exceeds the state's uncertainty {sigma}")]
    NotInformative {
        aid: Aid,
        systematic: f64,
        sigma: f64,
    },
}

/// Why the filter reset itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResetCause {
    /// The nominal state became non-finite.
    NonFiniteState,
    /// The covariance failed its check.
    Covariance(CovarianceFault),
    /// The position uncertainty grew beyond the limit.
    CovarianceBlowUp {
        position_sigma_m: f64,
    },
    /// The speed exceeded the limit.
    Speed {
        speed_m_s: f64,
    },
    /// Roll or pitch beyond what the body can take.
    Tilt,
    /// An estimated bias exceeded its limit.
    GyroBias,
    AccelBias,
    /// So many consecutive innovations of this aid (GNSS or magnetometer) were gated that the
    /// filter, not the sensor, is taken to be wrong; the state was reset to the measurement.
    Innovations(Aid),
}

/// The filter's flags and counters, for the caller's status bits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Status {
    /// Roll and pitch have been set from gravity (by `align` or a gravity update).
    pub tilt_aligned: bool,
    /// Heading has been set from the magnetometer.
    pub heading_aligned: bool,
    /// Position has been set from GNSS.
    pub position_aligned: bool,
    /// The stationarity detector's verdict on the latest IMU sample.
    pub stationary: bool,
    /// Divergence resets since the filter was made; compare with an earlier value to see
    /// whether one happened in between.
    pub resets: u32,
    /// The cause of the latest reset.
    pub last_reset: Option<ResetCause>,
    /// Inputs refused as non-finite, out of range or a bad time step.
    pub rejected_inputs: u64,
    /// Updates refused by the innovation gate.
    pub gated_updates: u64,
}

/// `Ok` when every component of `v` is finite and within `limit` in magnitude; otherwise the
/// rejection naming `input` and the offending value.
pub(crate) fn check_vector(
    input: &'static str,
    v: &nalgebra::Vector3<f64>,
    limit: f64,
) -> Result<(), Rejected> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Rejected::NonFinite { input });
    }
    match v.iter().find(|x| x.abs() > limit) {
        Some(&value) => Err(Rejected::OutOfRange {
            input,
            value,
            limit,
        }),
        None => Ok(()),
    }
}

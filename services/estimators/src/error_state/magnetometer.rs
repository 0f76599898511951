//! Magnetometer heading update.
//!
//! The measurement is the **heading** from the tilt-compensated field (the field levelled with
//! the filter's own roll and pitch), not the full field vector. Why: a robot's field is
//! disturbed by its motors and by nearby steel; with a heading-only update such disturbances
//! can only bend the yaw, where a full-vector update would also tilt roll and pitch (which
//! gravity determines far better). It also needs neither the local inclination nor the field
//! strength, only the declination. The first heading initialises yaw directly.
//!
//! A heading Jacobian alone is not enough: the Kalman gain spreads the correction over every
//! state correlated with yaw, and with the tilt known better than the heading (an anisotropic
//! attitude covariance) part of it lands on roll and pitch. During handheld motion, where the
//! field's residual distortion changes the measured heading by degrees, that tilted x-io's
//! recording by 15°. The attitude correction is therefore restricted to a rotation about the
//! vertical (`Gain::AttitudeAbout`).
//!
//! With the local attitude error, a small body-frame rotation δθ changes the Z-Y-X yaw by
//! `(sin φ·δθ_y + cos φ·δθ_z)/cos θ`: the yaw row of the Euler-rate matrix.

use nalgebra::{Matrix1, RowSVector, Vector1, Vector3};

use super::covariance::{ACCEL_BIAS, ATTITUDE, N};
use super::kalman::{Gain, Measurement};
use super::rejection::check_vector;
use super::{Aid, ErrorStateEkf, Rejected, Update};
use crate::attitude::{wrap_pi, yaw_from_magnetic_field};
use crate::plausibility::MAX_MAGNETIC_FIELD_UT;

/// Weakest field taken for the Earth's, µT (the Earth's is 25–65 µT; much less means the
/// sensor is shielded or broken).
const MIN_MAGNETIC_FIELD_UT: f64 = 10.0;
/// Beyond this |cos θ| (pitch within about 6° of ±90°) heading is too ill-defined to update.
const MIN_COS_PITCH: f64 = 0.1;

impl ErrorStateEkf {
    /// Updates the heading from the magnetic field `field_ut` (body FLU, µT, hard- and soft-iron
    /// calibrated).
    pub fn update_magnetometer(&mut self, field_ut: &Vector3<f64>) -> Result<Update, Rejected> {
        let e = self.euler();
        let measured = self.magnetic_yaw(field_ut, e.roll, e.pitch)?;
        let sigma = self.settings.aiding_noise.magnetic_yaw_rad;
        let adopt = move |filter: &mut Self| {
            let e = filter.euler();
            filter.nominal.attitude =
                crate::attitude::quaternion_from_euler(e.roll, e.pitch, measured);
            let p = filter.covariance;
            filter.reset_block(
                ATTITUDE,
                [
                    p[(ATTITUDE, ATTITUDE)],
                    p[(ATTITUDE + 1, ATTITUDE + 1)],
                    sigma * sigma,
                ],
            );
            filter.status.heading_aligned = true;
        };
        if !self.status.heading_aligned {
            adopt(self);
            self.heading_aided();
            return Ok(Update {
                nis: 0.0,
                adopted: true,
            });
        }
        let (sin_roll, cos_roll) = e.roll.sin_cos();
        let cos_pitch = e.pitch.cos();
        let mut jacobian = RowSVector::<f64, N>::zeros();
        jacobian[ATTITUDE + 1] = sin_roll / cos_pitch;
        jacobian[ATTITUDE + 2] = cos_roll / cos_pitch;
        let measurement = Measurement::<1> {
            jacobian,
            residual: Vector1::new(wrap_pi(measured - e.yaw)),
            noise: Matrix1::new(sigma * sigma),
            // The vertical in the body frame: the correction turns the heading only.
            // and, through its correlations with the tilt, the heading would move the
            // accelerometer bias too.
            gain: Gain {
                attitude_about: Some(self.nominal.attitude.inverse() * Vector3::z()),
                frozen: &[ACCEL_BIAS],
                ..Gain::OPTIMAL
            },
        };
        let update = self.correct(Aid::Magnetometer, &measurement, Some(adopt))?;
        self.heading_aided();
        Ok(update)
    }

    /// Heading (rad, ENU, declination applied) of the field `field_ut` for a body at `roll` and
    /// `pitch`, after checking the field is plausible and heading is defined.
    pub(super) fn magnetic_yaw(
        &mut self,
        field_ut: &Vector3<f64>,
        roll: f64,
        pitch: f64,
    ) -> Result<f64, Rejected> {
        self.refuse_bad(check_vector(
            "magnetic field",
            field_ut,
            MAX_MAGNETIC_FIELD_UT,
        ))?;
        let norm_ut = field_ut.norm();
        if !(MIN_MAGNETIC_FIELD_UT..=MAX_MAGNETIC_FIELD_UT).contains(&norm_ut) {
            return self.refuse_bad(Err(Rejected::MagneticField {
                norm_ut,
                min_ut: MIN_MAGNETIC_FIELD_UT,
                max_ut: MAX_MAGNETIC_FIELD_UT,
            }));
        }
        if pitch.cos().abs() < MIN_COS_PITCH {
            return Err(Rejected::HeadingUndefined { pitch_rad: pitch });
        }
        // The field is at least 10 µT, so the only way to have no horizontal part is a field
        // along the vertical: heading undefined as well.
        let yaw = yaw_from_magnetic_field(field_ut, roll, pitch)
            .ok_or(Rejected::HeadingUndefined { pitch_rad: pitch })?;
        Ok(wrap_pi(yaw + self.settings.magnetic_declination_rad))
    }
}

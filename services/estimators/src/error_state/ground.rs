//! The non-holonomic constraint of a wheeled ground robot: it moves along its forward axis, so
//! its lateral and vertical body velocities are zero (up to slip and suspension travel, the
//! settings' `GroundConstraints::velocity_sigma_m_s`).
//!
//! The body velocity is `v_b = Rᵀ·v`; with the local attitude error `R_true = R·(I + [δθ]×)`,
//! `v_b,true ≈ v_b + Rᵀ·δv + [v_b]×·δθ`, so the rows are the lateral (y) and vertical (z) rows of
//! `[Rᵀ | [v_b]×]` on (δv, δθ). It ties the direction of the velocity to the heading and the
//! climb to the pitch, so a tilt error can no longer drive the velocity sideways or up; like the
//! zero-velocity update it may not change a heading nothing observes (`Gain::level_only`): the
//! velocity follows the heading, not the heading the velocity.

use nalgebra::{Matrix2, SMatrix, Vector2, Vector3};

use super::covariance::{skew, ATTITUDE, VELOCITY};
use super::kalman::{Gain, Measurement};
use super::{Aid, ErrorStateEkf, Rejected, Update};

impl ErrorStateEkf {
    /// Applies the constraint if the settings have `ground`; otherwise refuses with
    /// [`Rejected::NotStationary`] (the constraint does not apply to this body).
    pub fn update_non_holonomic(&mut self) -> Result<Update, Rejected> {
        let Some(ground) = self.settings.ground else {
            return Err(Rejected::NotStationary);
        };
        let (v_b, jacobian) = self.body_velocity([1, 2]);
        let sigma = ground.velocity_sigma_m_s;
        let measurement = Measurement::<2> {
            jacobian,
            residual: Vector2::new(-v_b.y, -v_b.z),
            noise: Matrix2::identity() * sigma * sigma,
            gain: Gain {
                level_only: self.level_only(),
                ..Gain::OPTIMAL
            },
        };
        self.correct(Aid::NonHolonomic, &measurement, None::<fn(&mut Self)>)
    }

    /// The body velocity `v_b = Rᵀ·v` and the rows of its Jacobian on (δv, δθ) for the body
    /// `axes` (0 forward, 1 left, 2 up): row `i` is row `axes[i]` of `[Rᵀ | [v_b]×]` (see the
    /// module's derivation). The wheel-speed update takes all three, the constraint two.
    pub(super) fn body_velocity<const M: usize>(
        &self,
        axes: [usize; M],
    ) -> (Vector3<f64>, SMatrix<f64, M, { super::N }>) {
        let r_t = self
            .nominal
            .attitude
            .inverse()
            .to_rotation_matrix()
            .into_inner();
        let v_b = r_t * self.nominal.velocity;
        let v_skew = skew(&v_b);
        let mut jacobian = SMatrix::<f64, M, { super::N }>::zeros();
        for (row, axis) in axes.into_iter().enumerate() {
            for j in 0..3 {
                jacobian[(row, VELOCITY + j)] = r_t[(axis, j)];
                jacobian[(row, ATTITUDE + j)] = v_skew[(axis, j)];
            }
        }
        (v_b, jacobian)
    }
}

//! The dissertation's calibration of its MPU-6050 and HMC5883L (§6.3, digest fusion-lns.md §5),
//! at the full precision the digest recomputed, in SI denominators.
//!
//! These are the fusion daemon's defaults for `calibration = "seed"` and the simulator's error
//! model for the same devices, so a simulated seed sensor corrected with these tables reads true.

use nalgebra::{Matrix3, Vector3};

use super::LinearSensorModel;

/// MPU-6050 at ±2 g: 16384 LSB per standard g.
pub const ACCEL_LSB_PER_M_S2: f64 = 16384.0 / crate::STANDARD_GRAVITY;
/// MPU-6050 at ±250 °/s: 131 LSB per °/s.
pub const GYRO_LSB_PER_RAD_S: f64 = 131.0 * 180.0 / std::f64::consts::PI;
/// HMC5883L at gain 1 (±1.3 Ga): 1090 LSB per gauss = 10.9 LSB per µT.
pub const MAG_LSB_PER_UT: f64 = 10.9;

/// Accelerometer bias left after the Table 6.4 calibration, one sigma per axis, m/s²: the RMS of
/// the three residuals the check of Table 6.5 found level (a_x 0.0042, a_y −0.0018 and
/// a_z − g = 9.818 − 9.8106 = 0.0074 m/s², L5753). The simulator draws its MPU-6050's turn-on
/// bias with it and the error-state filter starts its bias uncertainty from it: a filter that
/// believes the bias ten times larger than the sensor's reads the weak tilt information of a
/// straight drive (GNSS height and climb rate under acceleration, `error_state/settings.rs`)
/// as a reason to trade tilt for bias, which the gravity update at rest cannot undo.
pub const ACCEL_RESIDUAL_BIAS_M_S2: f64 = 0.005;

/// LSB per °/s → LSB per rad/s.
const PER_DEGREE_TO_PER_RADIAN: f64 = 180.0 / std::f64::consts::PI;

/// Table 6.4 (\[CHK\] full precision): `U = K·a + U0`, K in LSB per m/s².
pub fn accel_mpu6050() -> LinearSensorModel {
    let k = Matrix3::new(
        1664.23808, -3.47608, 81.20764, //
        8.66105, 1675.29647, 12.14204, //
        -79.59452, -22.20122, 1701.61761,
    );
    let u0 = Vector3::new(5.96038, 212.38231, 827.47479);
    LinearSensorModel::new(k, u0, Matrix3::zeros(), ACCEL_LSB_PER_M_S2)
        .expect("Table 6.4 is invertible")
}

/// The gyro, eq. 6.7: the corrected same-axis regression of Table Т.1 (N = 15; the printed
/// Table 6.6 is a mispairing bug), the static offsets and g-sensitivity of Table 6.7 (Z at the
/// digest's full precision). The seed measured no cross-axis rate terms, so K is diagonal.
pub fn gyro_mpu6050() -> LinearSensorModel {
    let k = Matrix3::from_diagonal(&Vector3::new(-132.253176, -130.280250, -130.407271))
        * PER_DEGREE_TO_PER_RADIAN;
    let u0 = Vector3::new(-260.29, 225.42, -116.68355);
    // Rows are output axes, columns the specific-force axes (Table 6.7 names b_xx, b_xz; b_yx,
    // b_yy; b_zy, b_zz).
    let b = Matrix3::new(
        0.0056984, 0.0, -0.021594, //
        0.049215, 0.059203, 0.0, //
        0.0, 0.0252895, 0.0578701,
    );
    LinearSensorModel::new(k, u0, b, GYRO_LSB_PER_RAD_S).expect("the gyro fit is invertible")
}

/// Table 6.10 (\[CHK\] full precision): `U = K·T + U0`; the seed's K is per nT (gamma), here per µT.
pub fn mag_hmc5883l() -> LinearSensorModel {
    let per_nt = Matrix3::new(
        0.0119726,
        -5.9333e-5,
        -1.1079e-4, //
        -1.0709e-4,
        0.0128809,
        -0.00189259, //
        -2.6362e-4,
        -3.4507e-4,
        0.00878491,
    );
    let u0 = Vector3::new(8.103645, -345.34068, 134.685883);
    LinearSensorModel::new(per_nt * 1000.0, u0, Matrix3::zeros(), MAG_LSB_PER_UT)
        .expect("Table 6.10 is invertible")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inverse printed at L5715–5730 was computed from the rounded A of the text; ours from
    /// the full-precision K agrees to the rounding of A.
    #[test]
    fn accel_inverse_matches_the_printed_q() {
        let printed = Matrix3::new(
            0.000599502462790131,
            8.64670928971148e-07,
            -2.86166849388068e-05, //
            -3.30225503214082e-06,
            0.000596848075246472,
            -4.10125111710297e-06, //
            2.79991243748909e-05,
            7.82717001940275e-06,
            0.000586284024651718,
        );
        let q = *accel_mpu6050().k_inverse();
        for (ours, theirs) in q.iter().zip(printed.iter()) {
            assert!((ours - theirs).abs() < 1e-9, "{ours} vs {theirs}");
        }
    }

    /// Table 6.5: the 30° row, a = Q(U − U0) with the table's U0.
    #[test]
    fn accel_reproduces_table_6_5() {
        let model = accel_mpu6050();
        let u = Vector3::new(407.669, 8414.885, 15219.394);
        let a = model.correct_codes(&u, &Vector3::zeros());
        assert!(
            (a - Vector3::new(-0.1639, 4.835, 8.513)).norm() < 2e-3,
            "{a}"
        );
    }

    /// Table 6.8, Z column: ω = (U − U0 − b_zz·g)/k_z for rotation about Z at a = (0, 0, g).
    #[test]
    fn gyro_reproduces_table_6_8_z() {
        let model = gyro_mpu6050();
        let a = Vector3::new(0.0, 0.0, 9.8106);
        // Rows of Т.1 (Z output) and the measured rates of Table 6.8.
        for (u_z, measured_dps) in [
            (19425.1257, -149.8478),
            (-117.08556, 0.007436),
            (-13202.44, 100.3497),
        ] {
            // X and Y outputs at rest, so only ω_z is non-zero.
            let mut codes = model.u0() + model.b() * a;
            codes.z = u_z;
            let w = model.correct_codes(&codes, &a);
            assert!(
                (w.z.to_degrees() - measured_dps).abs() < 1e-3,
                "{} vs {measured_dps}",
                w.z.to_degrees()
            );
        }
    }

    /// Position a at 0°: T = (B_h, 0, B_v) exactly, by construction of the fit (digest §5.3).
    #[test]
    fn mag_reproduces_the_identity_at_position_a_0() {
        let model = mag_hmc5883l();
        let t = model.correct_codes(
            &Vector3::new(240.3558, -258.4923, -282.8714),
            &Vector3::zeros(),
        );
        let expected = Vector3::new(18.964, 0.0, -46.962);
        assert!((t - expected).norm() < 0.05, "{t}");
    }
}

//! The calibration models of the dissertation's §6.3 (digest fusion-lns.md §5): the fits from
//! per-position mean outputs, and the TOML block the configuration accepts.
//!
//! Inputs may be the per-position means themselves or raw recordings (many rows per position):
//! both are averaged per position with [`Means`], which holds one running sum per position and so
//! streams any file length in constant memory.

pub mod accel;
pub mod gyro;
pub mod mag;
pub mod toml_block;

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};

/// Running means of D channels per key (a position, a rate point, ...).
#[derive(Debug, Clone)]
pub struct Means<K: Ord, const D: usize> {
    sums: BTreeMap<K, ([f64; D], u64)>,
}

impl<K: Ord, const D: usize> Default for Means<K, D> {
    fn default() -> Self {
        Self {
            sums: BTreeMap::new(),
        }
    }
}

impl<K: Ord, const D: usize> Means<K, D> {
    pub fn add(&mut self, key: K, values: [f64; D]) {
        let entry = self.sums.entry(key).or_insert(([0.0; D], 0));
        for (sum, value) in entry.0.iter_mut().zip(values) {
            *sum += value;
        }
        entry.1 += 1;
    }

    /// The mean of a key, or None when no row had it.
    pub fn mean(&self, key: &K) -> Option<[f64; D]> {
        self.sums
            .get(key)
            .map(|(sum, count)| sum.map(|s| s / *count as f64))
    }

    /// Every key with its mean, in key order.
    pub fn iter(&self) -> impl Iterator<Item = (&K, [f64; D])> {
        self.sums
            .iter()
            .map(|(key, (sum, count))| (key, sum.map(|s| s / *count as f64)))
    }

    pub fn len(&self) -> usize {
        self.sums.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sums.is_empty()
    }
}

/// The affine model U = K·x + U0 shared by the three sensors (eqs. 6.2, 6.7 without the g
/// terms, 6.8), applied backwards as x = K⁻¹(U − U0).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineModel {
    pub k: Matrix3<f64>,
    pub u0: Vector3<f64>,
}

impl AffineModel {
    /// K⁻¹, or an error naming the sensor when K is singular (a channel that did not respond, a
    /// position recorded twice under two numbers, ...).
    pub fn inverse(&self, what: &str) -> Result<Matrix3<f64>, String> {
        // A relative threshold: K of a working sensor is close to diagonal with entries of the
        // scale factor's size, so det/|K|³ near 0 means a lost axis, not small units.
        let scale = self.k.abs().max().max(f64::MIN_POSITIVE);
        if (self.k.determinant() / scale.powi(3)).abs() < 1e-9 {
            return Err(format!(
                "{what}: the coefficient matrix K is singular (det = {:e}); check that every \
                 channel responds and the positions are labelled as the table expects",
                self.k.determinant()
            ));
        }
        self.k
            .try_inverse()
            .ok_or_else(|| format!("{what}: the coefficient matrix K is singular"))
    }
}

/// The axis names used in the inputs.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// Index of an axis name (x, y, z; case-insensitive).
pub fn axis_index(name: &str) -> Option<usize> {
    AXES.iter().position(|a| a.eq_ignore_ascii_case(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn means_average_per_key() {
        let mut means = Means::<u8, 2>::default();
        means.add(1, [1.0, 10.0]);
        means.add(1, [3.0, 20.0]);
        means.add(2, [5.0, 5.0]);
        assert_eq!(means.mean(&1), Some([2.0, 15.0]));
        assert_eq!(means.mean(&2), Some([5.0, 5.0]));
        assert_eq!(means.mean(&3), None);
        assert_eq!(means.len(), 2);
    }

    #[test]
    fn singular_model_is_an_error() {
        let model = AffineModel {
            k: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
            u0: Vector3::zeros(),
        };
        assert!(model.inverse("accel").unwrap_err().contains("singular"));
    }
}

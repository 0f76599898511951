//! One adapter per estimation method: each turns the engine's samples into its filter's inputs
//! and its filter's state into an [`super::Estimate`].

pub mod complementary;
pub mod error_state;
pub mod gravity_kf;
mod imu_steps;
pub mod lns;
pub mod mekf;
mod newest;

use super::estimator::{Estimator, Method};

/// A fresh estimator of `method`.
pub fn build(method: &Method) -> Box<dyn Estimator> {
    match method {
        Method::Complementary(c) => Box::new(complementary::Complementary::new(c)),
        Method::GravityKf(s) => Box::new(gravity_kf::GravityKfAdapter::new(s)),
        Method::Lns(crate::lns::LnsModel::Dissertation(s)) => Box::new(lns::LnsAdapter::new(s)),
        Method::Lns(crate::lns::LnsModel::Ground(s)) => {
            Box::new(error_state::ErrorStateAdapter::ground_lns(s))
        }
        Method::ErrorState(s) => Box::new(error_state::ErrorStateAdapter::new(s)),
        Method::Mekf(s) => Box::new(mekf::Mekf::new(s)),
        #[cfg(test)]
        Method::Test(make) => make(),
    }
}

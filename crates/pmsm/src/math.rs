//! The scalar trait and angle wraps of the plant, re-exported from the ground-floor crate
//! [`numerics`] (which holds the one libm gateway, [`numerics::gateway`]), so that
//! `pmsm::math::Real`, `pmsm::math::wrap_pi` and friends keep working for the crates above.

pub use numerics::real::{PI, Real, TAU, wrap_2pi, wrap_pi};

//! Vehicle-only integration (spec vehicle §7 "vehicle-only mode"): the classic RK4 of
//! [`numerics::ode`] over [`State`] with the inputs held over the step. The coupled motor +
//! vehicle integrator lives in the engine crate; this one serves tests, benches and studies without
//! motors.

use crate::dynamics::rhs;
use crate::params::Params;
use crate::state::{Inputs, State};
use numerics::ode::{self, OdeState};

impl OdeState for State {
    /// `self + k·d` component-wise ([`State::axpy`]).
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        State::axpy(self, k, d)
    }
}

/// One classic RK4 step of size `h` [s] with `inputs` held constant (spec vehicle §7):
/// x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄), accumulated in that fixed order. Use h ≤ 1e-4 s (slip-mode
/// stability, §2.4).
pub fn rk4_step(p: &Params, s: &State, inputs: &Inputs, h: f64) -> State {
    rk4_step_with(s, h, |x| rhs(p, x, inputs).0)
}

/// One classic RK4 step of size `h` [s] for any derivative function `f` of the state, e.g. the
/// §8 constant-speed harness that zeroes dv_x/dt (spec vehicle §7, §8); [`numerics::rk4_step`]
/// of the autonomous system.
#[inline]
pub fn rk4_step_with(s: &State, h: f64, mut f: impl FnMut(&State) -> State) -> State {
    ode::rk4_step(s, 0.0, h, |_, x| f(x))
}

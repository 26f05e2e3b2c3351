//! Vehicle-only integration (spec vehicle §7 "vehicle-only mode"): classic RK4 over
//! [`State::axpy`] with the inputs held over the step. The coupled motor + vehicle integrator lives
//! in the engine crate; this one serves tests, benches and studies without motors.

use crate::dynamics::rhs;
use crate::params::Params;
use crate::state::{Inputs, State};

/// One classic RK4 step of size `h` [s] with `inputs` held constant (spec vehicle §7):
/// x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄), accumulated in that fixed order. Use h ≤ 1e-4 s (slip-mode
/// stability, §2.4).
pub fn rk4_step(p: &Params, s: &State, inputs: &Inputs, h: f64) -> State {
    rk4_step_with(s, h, |x| rhs(p, x, inputs).0)
}

/// One classic RK4 step of size `h` [s] for any derivative function `f` of the state, e.g. the
/// §8 constant-speed harness that zeroes dv_x/dt (spec vehicle §7, §8).
#[inline]
pub fn rk4_step_with(s: &State, h: f64, mut f: impl FnMut(&State) -> State) -> State {
    let k1 = f(s);
    let k2 = f(&s.axpy(0.5 * h, &k1));
    let k3 = f(&s.axpy(0.5 * h, &k2));
    let k4 = f(&s.axpy(h, &k3));
    let h6 = h / 6.0;
    let h3 = h / 3.0;
    s.axpy(h6, &k1).axpy(h3, &k2).axpy(h3, &k3).axpy(h6, &k4)
}

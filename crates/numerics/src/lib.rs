//! # numerics — the ground floor every evtraction crate stands on
//!
//! Written once, used by `pmsm`, `dtc`, `observer`, `nn`, `vehicle` and the engine:
//! * [`real`]: the [`Real`] scalar trait (f64 in the simulator, f32 on a Cortex-M4F), the angle
//!   wraps [`wrap_2pi`] / [`wrap_pi`] (spec motor-control §0) and the f32 sin/cos kernel
//!   [`real::trig32`];
//! * [`gateway`]: the f64 free functions (sin, cos, atan, tanh, sqrt, exp, pow, … and their
//!   four-lane forms) — the one place where a transcendental function is evaluated (spec
//!   motor-control "Decisions", spec vehicle Decision 5: bit-exact everywhere);
//! * [`ode`]: [`OdeState`], the classic fixed-step RK4 (spec motor-control §1.4, spec vehicle
//!   §7) and Butcher's sixth-order RK6 ([`rk6_step`]), one fixed order of operations each;
//! * [`validate`]: the typed [`ParamError`] and the validators [`positive`], [`non_negative`],
//!   [`finite`], [`in_range`] (CONVENTIONS 6).
//!
//! `#![no_std]`, no heap, no features: the same bits on the host and on the microcontroller.
#![no_std]
#![warn(missing_docs)]

pub mod gateway;
pub mod ode;
pub mod real;
pub mod validate;

pub use gateway::Kernels;
pub use ode::{OdeState, RkMethod, rk4_step, rk4_step_from_k1, rk6_step};
pub use real::{PI, Real, TAU, wrap_2pi, wrap_pi};
pub use validate::{ParamError, finite, in_range, non_negative, positive};

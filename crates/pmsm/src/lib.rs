//! # pmsm — the interior permanent-magnet synchronous machine and its inverter
//!
//! Physics crate of evtraction (spec `motor-control.md` §0–§2):
//! * [`math`]: the [`Real`] scalar trait (f32/f64) and the angle wraps, from [`numerics`] (the
//!   single libm gateway);
//! * [`frames`]: `Abc`/`AlphaBeta`/`Dq` and the amplitude-invariant Clarke/Park transforms;
//! * [`params`]: Table 1 motor parameters with the `table1_reproduce` / `table1_stated` presets, and
//!   the controllers' [`MotorModel`];
//! * [`inverter`]: the two-level three-leg VSI (switch state → αβ voltage, DC-link current);
//! * [`nonideal`]: the inverter's dead time and conduction drops (`[inverter]`, off by default);
//! * [`dc_link`]: battery, internal resistance and DC-link capacitor (`[inverter.dc_link]`, off by
//!   default);
//! * [`plant`]: the flux-state dq model and the mechanical equation, generic over its
//!   [`Magnetics`] (constant inductances by default);
//! * [`fluxmap`]: magnetic saturation from flux maps (`[motor] model = "flux_map"`, feature
//!   `alloc`);
//! * [`rk4_step`] / [`OdeState`]: the fixed-step integrator of §1.4 ([`numerics::ode`]).
//!
//! `#![no_std]`; the `alloc` feature adds [`fluxmap`] (its grids are heap-allocated), `std`
//! implies it and forwards to serde.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod dc_link;
#[cfg(feature = "alloc")]
pub mod fluxmap;
pub mod frames;
pub mod inverter;
pub mod math;
pub mod nonideal;
pub mod params;
pub mod plant;

pub use dc_link::{DcLinkParams, DcMeasurement};
pub use frames::{Abc, AlphaBeta, Dq};
pub use inverter::{InverterParams, PwmDuties, SwitchState};
pub use math::Real;
pub use numerics::ode::{OdeState, RkMethod, rk4_step, rk4_step_from_k1, rk6_step};
pub use numerics::validate::ParamError;
pub use params::{MechParams, MotorModel, MotorParams};
pub use plant::{
    LinearMagnetics, Machine, MachineOutputs, MachineState, Magnetics, SMALL_ANGLE_MAX_RAD, rotate_back,
    rotate_back_lanes, small_sin_cos,
};

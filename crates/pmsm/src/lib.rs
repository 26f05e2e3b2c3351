//! # pmsm — the interior permanent-magnet synchronous machine and its inverter
//!
//! Physics crate of evtraction (spec `motor-control.md` §0–§2):
//! * [`math`]: the single libm gateway and the [`Real`] scalar trait (f32/f64);
//! * [`frames`]: `Abc`/`AlphaBeta`/`Dq` and the amplitude-invariant Clarke/Park transforms;
//! * [`params`]: Table 1 motor parameters with the `table1_reproduce` / `table1_stated` presets, and
//!   the controllers' [`MotorModel`];
//! * [`inverter`]: the two-level three-leg VSI (switch state → αβ voltage, DC-link current);
//! * [`plant`]: the flux-state dq model and the mechanical equation;
//! * [`rk4`]: the fixed-step integrator.
//!
//! `#![no_std]`; the `std` feature only forwards to serde.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod error;
pub mod frames;
pub mod inverter;
pub mod math;
pub mod params;
pub mod plant;
pub mod rk4;
pub mod trig32;

pub use error::ParamError;
pub use frames::{Abc, AlphaBeta, Dq};
pub use inverter::{InverterParams, PwmDuties, SwitchState};
pub use math::Real;
pub use params::{MechParams, MotorModel, MotorParams};
pub use plant::{Machine, MachineOutputs, MachineState};
pub use rk4::{OdeState, rk4_step};

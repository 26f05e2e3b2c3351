//! # vehicle — four-wheel EV body, wheels, tyres, load transfer, steering and electric differential
//!
//! Physics crate of evtraction (spec `vehicle.md`). It knows nothing of motors: the engine couples
//! it to the four drives by integrating [`State`] together with the motor states.
//!
//! * [`params`]: all of §0.3 ([`Params::paper`]), gear ratio and motor inertia/friction (Decisions 7, 8);
//! * [`body`]: §1 longitudinal, lateral and yaw dynamics;
//! * [`wheel`]: §2 contact velocities, slip ratio (start-from-rest floor §2.4), spin dynamics;
//! * [`tyre`]: §3.1 Magic Formula / Burckhardt, §3.2 linear lateral, §3.3 friction circle;
//! * [`load_transfer`]: §3.4 normal loads from the lagged accelerations â_x, â_y;
//! * [`resistance`]: §4 drag, rolling resistance, grade;
//! * [`steering`]: §5.1 Ackermann and parallel front-wheel angles;
//! * [`differential`]: §5.2 electric differential, per-side speed references;
//! * [`scenario`]: §6.2/§6.3 Test 2 timelines, §6.5 sanity values, §8 anchor;
//! * [`dynamics`]: the right-hand side [`rhs`] and its [`Diagnostics`];
//! * [`integrate`]: vehicle-only RK4 (§7), the classic RK4 of [`numerics::ode`].
//!
//! ## Coupling to the motors (spec vehicle §2.1, §7, Decision 7)
//! The wheel speed `State::wheel_speed[i]` is the **only** copy of the mechanical speed: motor i turns
//! at G·Ω_i. This crate owns the whole mechanical equation of the wheel+rotor,
//! J_i dΩ_i/dt = G·T_em,i − T_load,i − G²f_vΩ_i with J_i = J_w + G²J_m, so the engine passes
//! `Inputs::wheel_torque[i] = G·T_em,i` (air-gap torque, nothing subtracted) and must not integrate
//! the motor's own mechanical equation.
//!
//! ```
//! use vehicle::{Inputs, Params, Scenario, State, rhs, rk4_step, side_refs};
//! let p = Params::paper();
//! let sc = Scenario::paper();
//! let mut s: State = sc.initial_state(&p);
//! for k in 0..100u64 {
//!     let delta = sc.steering(k, 100_000); // h = 0.1 ms as an integer tick
//!     let refs = side_refs(&p, sc.speed_ref(k, 100_000), delta, sc.ed_mode); // Ω*_right, Ω*_left
//!     let t_em = [p.motor_torque_max_nm; 4]; // the motors' air-gap torques
//!     let inp = Inputs::from_steering(&p, delta, t_em.map(|t| p.wheel_torque_from_motor(t)));
//!     s = rk4_step(&p, &s, &inp, 1e-4);
//!     assert!(refs.right == refs.left);
//! }
//! let (ds, diag) = rhs(&p, &s, &Inputs::default());
//! let sum_fz: f64 = diag.fz_n.iter().sum();
//! assert!(s.vx > 0.0 && ds.r == 0.0 && (sum_fz - p.mass_kg * p.gravity_mps2).abs() < 1e-9);
//! ```
//!
//! `#![no_std]`, no heap; the `std` feature only forwards to serde. All transcendental functions go
//! through [`numerics::gateway`] (libm), so runs are bit-identical across platforms; parameter
//! errors are [`numerics::validate::ParamError`] (re-exported as [`ParamError`]).
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod body;
pub mod differential;
pub mod dynamics;
pub mod integrate;
pub mod load_transfer;
pub mod params;
pub mod resistance;
pub mod scenario;
pub mod state;
pub mod steering;
pub mod tyre;
pub mod wheel;

pub use differential::{EdMode, SideRefs, side_refs};
pub use dynamics::{Diagnostics, Powers, RhsContext, derivative_with, rhs, rhs_with};
pub use integrate::{rk4_step, rk4_step_with};
pub use numerics::validate::ParamError;
pub use params::{Kinematics, Params};
pub use scenario::Scenario;
pub use state::{Energy, Inputs, State};
pub use steering::SteeringGeometry;
pub use tyre::LongitudinalTyre;

#![doc = include_str!("../README.md")]
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod active_flux;
pub mod mech;
pub mod mras;
pub mod params;

pub use active_flux::active_flux_angle;
pub use mech::{MechEstimate, MechObserver, MechObserverParams};
pub use mras::{Mras, MrasEstimate};
pub use params::{Discretisation, MrasLaw, MrasParams, VoltageTiming, euler_speed_elec_bound};
